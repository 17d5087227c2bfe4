// geoposed: the service and its tools, one subcommand each (see --help).

#include <CLI/CLI.hpp>
#include <iostream>

#include "cli/conventions.hpp"
#include "commands/commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"geoposed: globally registered 6-DoF camera pose from camera, GNSS and IMU",
               "geoposed"};
  app.set_version_flag("--version", std::string("geoposed ") + GEOPOSED_VERSION);
  app.require_subcommand(1);
  app.footer(
      "Exit status: 0 success; 1 the work failed (bad input, named with its file, line or\n"
      "field; I/O; devices); 2 bad usage (unknown command or option, missing or invalid\n"
      "value); 3 'bench --check': a target was not met.");
  int exit_code = 0;
  geoposed::commands::register_session(app, exit_code);
  geoposed::commands::register_gnss(app, exit_code);
  geoposed::commands::register_bench(app, exit_code);
  geoposed::commands::register_simulate(app, exit_code);
  geoposed::commands::register_replay(app, exit_code);
  geoposed::commands::register_refine(app, exit_code);
  geoposed::commands::register_run(app, exit_code);
  geoposed::commands::register_record(app, exit_code);
  geoposed::commands::register_magnetic(app, exit_code);
  geoposed::commands::register_calibrate(app, exit_code);
  geoposed::commands::register_export(app, exit_code);
  if (const auto status = geoposed::cli::parse(app, argc, argv, std::cout, std::cerr))
    return *status;
  return exit_code;
}
