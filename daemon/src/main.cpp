// geoposed: the service and its tools, one subcommand each (see --help).

#include <CLI/CLI.hpp>

#include "commands/commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"geoposed: globally registered 6-DoF camera pose from camera, GNSS and IMU"};
  app.set_version_flag("--version", std::string("geoposed ") + GEOPOSED_VERSION);
  app.require_subcommand(1);
  int exit_code = 0;
  geoposed::commands::register_session(app, exit_code);
  geoposed::commands::register_gnss(app, exit_code);
  geoposed::commands::register_bench(app, exit_code);
  geoposed::commands::register_simulate(app, exit_code);
  geoposed::commands::register_replay(app, exit_code);
  geoposed::commands::register_run(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return exit_code;
}
