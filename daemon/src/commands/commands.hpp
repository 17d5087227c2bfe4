#pragma once
// Registration of the `geoposed` subcommands. Each register_* function adds one
// subcommand (with its options and --help) to the application; the callback it installs
// runs the command and sets `exit_code`.

#include <CLI/CLI.hpp>

namespace geoposed::commands {

/// `geoposed session info DIR`
void register_session(CLI::App& app, int& exit_code);

/// `geoposed gnss decode [FILE|-]`
void register_gnss(CLI::App& app, int& exit_code);
/// `geoposed bench`
void register_bench(CLI::App& app, int& exit_code);
/// `geoposed simulate --out DIR [--scenario NAME] [--seed N] [--duration S]`, `--list`
void register_simulate(CLI::App& app, int& exit_code);
/// `geoposed replay SESSION [--out DIR] [--speed F] [--no-slam] ...`
void register_replay(CLI::App& app, int& exit_code);
/// `geoposed refine SESSION --out DIR [--covariance-every N] [--quiet]`
void register_refine(CLI::App& app, int& exit_code);
/// `geoposed run --config FILE [--gpsd ADDR] [--socket PATH]`
void register_run(CLI::App& app, int& exit_code);
/// `geoposed record --config FILE --out DIR [--duration S]`
void register_record(CLI::App& app, int& exit_code);
/// `geoposed magnetic LAT LON [HEIGHT] [--date YYYY-MM-DD] [--json]`
void register_magnetic(CLI::App& app, int& exit_code);
/// `geoposed calibrate camera IMAGES... --board COLSxROWS --square M [--model M] --out FILE`
void register_calibrate(CLI::App& app, int& exit_code);
/// `geoposed export colmap SESSION DIR`
void register_export(CLI::App& app, int& exit_code);

}  // namespace geoposed::commands
