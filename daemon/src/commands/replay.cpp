// `geoposed replay SESSION [options]`: the whole pipeline on a recorded session
// ("simulation mode"), per ../shared/spec/cli.md.

#include <iostream>
#include <memory>

#include "commands.hpp"
#include "geoposed/core/error.hpp"
#include "geoposed/pipeline/pacer.hpp"
#include "geoposed/pipeline/pipeline_config.hpp"
#include "geoposed/pipeline/replay.hpp"
#include "geoposed/service/config.hpp"
#include "geoposed/service/logging.hpp"
#include "geoposed/service/notifier.hpp"
#include "geoposed/service/publisher.hpp"
#include "publishing_sink.hpp"

namespace geoposed::commands {
namespace {

struct ReplayArgs {
  std::string session;
  std::string out;
  std::string speed = "max";
  std::string config;
  std::string socket;
  std::string gpsd;
  bool no_slam = false;
  bool sequential = false;
};

int run_replay_command(const ReplayArgs& a) {
  pipeline::ReplayOptions o;
  o.session = a.session;
  if (!a.out.empty()) o.out = a.out;
  if (!pipeline::parse_speed(a.speed, o.speed)) {
    std::cerr << "geoposed replay: --speed: '" << a.speed
              << "' is not a positive number or 'max'\n";
    return 2;
  }
  o.slam = !a.no_slam;
  o.sequential = a.sequential;
  try {
    // --config: the service's file. Session calibration wins; the file fills in what the
    // session lacks (and its origin when the session has none). Its socket/gpsd apply
    // unless --socket/--gpsd are given; replay serves only when one of them is set.
    service::PublisherConfig pc;
    pc.socket_path.clear();  // none unless given (--gpsd alone serves only gpsd)
    bool serve = !a.socket.empty() || !a.gpsd.empty();
    if (!a.config.empty()) {
      const service::ServiceConfig sc = service::load_service_config(a.config);
      const pipeline::PipelineConfig pl = pipeline::load_pipeline_config(a.config);
      service::configure_logging(sc.log_level);
      pc = sc.publisher;
      if (!sc.socket_given) pc.socket_path.clear();
      serve = serve || sc.socket_given || sc.gpsd_given;
      o.config_calibration = pl.calibration;
      o.config_origin = pl.origin;
    }
    if (!a.socket.empty()) pc.socket_path = a.socket;
    if (!a.gpsd.empty()) pc.gpsd_address = a.gpsd;
    if (o.slam)
      std::cerr << "geoposed replay: note: the SLAM back end is not implemented yet; "
                   "running fusion only (as with --no-slam)\n";
    // --socket / --gpsd: serve clients exactly as the service does, while replaying.
    std::unique_ptr<service::Publisher> publisher;
    std::unique_ptr<PublishingSink> publishing;
    service::Notifier notifier;
    if (serve) {
      pc.software_version = GEOPOSED_VERSION;
      publisher = std::make_unique<service::Publisher>(pc);
      publisher->start();
      const SessionLayout layout = open_session(o.session);
      const SessionCalibration cal =
          pipeline::merge_calibration(layout.metadata.calibration, o.config_calibration);
      if (cal.cam0) publisher->publish(*cal.cam0);
      publishing = std::make_unique<PublishingSink>(
          *publisher, notifier,
          layout.metadata.origin ? layout.metadata.origin : o.config_origin);
      o.extra_sinks.push_back(publishing.get());
      notifier.ready();
      notifier.status("replaying " + a.session);
    }
    const pipeline::ReplayResult r = pipeline::run_replay(o);
    if (publisher) {
      notifier.status("replay finished");
      notifier.stopping();
      publisher->stop();
    }
    std::cout << r.summary_json;
    return 0;
  } catch (const InputError& e) {
    std::cerr << "geoposed replay: " << e.what() << '\n';
    return 1;
  } catch (const std::runtime_error& e) {  // the publisher could not open its socket
    std::cerr << "geoposed replay: " << e.what() << '\n';
    return 1;
  }
}

}  // namespace

void register_replay(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<ReplayArgs>();
  CLI::App* cmd = app.add_subcommand(
      "replay", "Run the whole pipeline on a recorded session (simulation mode)");
  cmd->add_option("SESSION", args->session, "Session directory")->required();
  cmd->add_option("--out", args->out,
                  "Write the result files (filter.tum, camera.tum, ...) below DIR");
  cmd->add_option("--speed", args->speed,
                  "Replay at F times real time; 'max' (default) as fast as possible. "
                  "Results do not depend on it.");
  cmd->add_option("--config", args->config,
                  "The service's configuration file: its calibration fills in what the session "
                  "lacks (session.yaml wins), its origin applies when the session has none, "
                  "its service.socket/gpsd apply unless --socket/--gpsd are given");
  cmd->add_option("--socket", args->socket, "Serve clients on this socket while replaying");
  cmd->add_option("--gpsd", args->gpsd, "Also serve the gpsd-compatible protocol on ADDR");
  cmd->add_flag("--no-slam", args->no_slam, "Fusion only (GNSS + IMU + magnetometer)");
  cmd->add_flag("--sequential", args->sequential,
                "Run reader and fusion on one thread (same results; for checking that)");
  cmd->callback([args, &exit_code] { exit_code = run_replay_command(*args); });
}

}  // namespace geoposed::commands
