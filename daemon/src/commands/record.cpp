// `geoposed record --config FILE --out DIR [--duration S]`: the live devices recorded
// into a session. The recording itself is app::RecordService (daemon/app); this file
// parses the options and prints the counters.

#include <iostream>
#include <memory>

#include "commands.hpp"
#include "geoposed/app/record_service.hpp"
#include "geoposed/core/error.hpp"

namespace geoposed::commands {

void register_record(CLI::App& app, int& exit_code) {
  struct Args {
    std::string config, out;
    double duration_s = 0;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "record",
      "Record the configured live devices (the same devices: section as `run`) into a "
      "session at DIR (docs/recording.md)");
  cmd->add_option("--config", args->config, "Configuration file (e.g. /etc/geoposed/geoposed.yaml)")
      ->required();
  cmd->add_option("--out", args->out, "The session directory to write (must not hold a session)")
      ->required();
  cmd->add_option("--duration", args->duration_s,
                  "Stop after S seconds (default: until SIGTERM or SIGINT)")
      ->check(CLI::PositiveNumber);
  cmd->footer(
      "Writes imu0/data.csv, mag0/data.csv, gnss0/nmea.txt (each sentence with its host\n"
      "receive time), pps0/data.csv, cam0/data.csv with cam0/data/<t_ns>.png (8-bit grey),\n"
      "and session.yaml (the calibration and origin of the configuration; without an\n"
      "origin there, the first 3D GNSS fix's position, session.yaml then replaced\n"
      "atomically). Readable by `geoposed session info` and `geoposed replay` while and\n"
      "after it is written.\n"
      "Crash safety: rows are flushed (and the filesystem synced) every 0.5 s; an image is\n"
      "renamed into place before its row is written. A killed recorder loses at most the\n"
      "last second; `session info` names a truncated last row.\n"
      "Stops on SIGTERM, SIGINT, SIGQUIT, SIGHUP or at the end of --duration with a clean\n"
      "close, then prints one JSON object: rows, offered and dropped samples per stream,\n"
      "images, flushes, the origin and its source.\n"
      "A write error (disk full, I/O) names the file, stops the recording and exits 1.");
  cmd->callback([args, &exit_code] {
    try {
      app::RecordServiceOptions o;
      o.config = args->config;
      o.out = args->out;
      if (args->duration_s > 0) o.duration_s = args->duration_s;
      app::RecordService service(o);
      const app::RecordResult r = service.run();
      std::cout << r.summary_json << std::endl;
      exit_code = r.exit_code;
    } catch (const InputError& e) {
      std::cerr << "geoposed record: " << e.what() << '\n';
      exit_code = 1;
    } catch (const std::exception& e) {  // devices
      std::cerr << "geoposed record: " << e.what() << '\n';
      exit_code = 1;
    }
  });
}

}  // namespace geoposed::commands
