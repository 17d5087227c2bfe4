// `geoposed run --config FILE [--gpsd ADDR] [--socket PATH]`: the live service.
// The service itself is app::LiveService (daemon/app); this file parses the options.

#include <iostream>
#include <memory>

#include "commands.hpp"
#include "geoposed/app/live_service.hpp"
#include "geoposed/core/error.hpp"

namespace geoposed::commands {

void register_run(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<app::LiveServiceOptions>();
  args->software_version = GEOPOSED_VERSION;
  CLI::App* cmd = app.add_subcommand(
      "run", "The live service: drivers on real devices, publishing on the configured socket");
  cmd->add_option("--config", args->config, "Configuration file (e.g. /etc/geoposed/geoposed.yaml)")
      ->required();
  cmd->add_option("--gpsd", args->gpsd,
                  "Serve the gpsd-compatible protocol on ADDR (HOST:PORT or a socket path); "
                  "overrides service.gpsd");
  cmd->add_option("--socket", args->socket, "Pose socket path; overrides service.socket");
  cmd->callback([args, &exit_code] {
    try {
      app::LiveService service(*args);
      exit_code = service.run();
    } catch (const InputError& e) {
      std::cerr << "geoposed run: " << e.what() << '\n';
      exit_code = 1;
    } catch (const std::exception& e) {  // sockets, devices
      std::cerr << "geoposed run: " << e.what() << '\n';
      exit_code = 1;
    }
  });
}

}  // namespace geoposed::commands
