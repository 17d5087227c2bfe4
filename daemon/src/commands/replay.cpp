// `geoposed replay SESSION [options]`: the whole pipeline on a recorded session
// ("simulation mode"), per ../shared/spec/cli.md.

#include <atomic>
#include <chrono>
#include <iostream>
#include <memory>
#include <thread>

#include "cli/progress.hpp"
#include "commands.hpp"
#include "geoposed/app/configuration.hpp"
#include "geoposed/app/periodic_status.hpp"
#include "geoposed/app/publishing_sink.hpp"
#include "geoposed/app/signals.hpp"
#include "geoposed/app/status_reporter.hpp"
#include "geoposed/core/error.hpp"
#include "geoposed/pipeline/pacer.hpp"
#include "geoposed/pipeline/pipeline_config.hpp"
#include "geoposed/pipeline/replay.hpp"
#include "geoposed/pipeline/status.hpp"
#include "geoposed/service/logging.hpp"
#include "geoposed/service/notifier.hpp"
#include "geoposed/service/publisher.hpp"
#include "latency_trace.hpp"
#include "replay_progress.hpp"

namespace geoposed::commands {
namespace {

struct ReplayArgs {
  std::string session;
  std::string out;
  std::string speed = "max";
  std::string config;
  std::string socket;
  std::string gpsd;
  std::string latency_trace;
  std::string fusion_trace;
  unsigned wait_clients = 0;
  double linger_s = 0;
  double pose_rate_hz = 0;
  bool no_slam = false;
  bool sequential = false;
  bool imu_poses = false;
  bool quiet = false;
};

/// Clients counted by --wait-clients: pose-socket clients that subscribed to something,
/// gpsd clients with ?WATCH enabled.
std::uint32_t waiting_clients(const service::Publisher& p) {
  const service::PublisherStats s = p.stats();
  return s.subscribed + s.gpsd_watching;
}

void wait_for_clients(const service::Publisher& p, service::Notifier& notifier, unsigned n,
                      const std::atomic<bool>& stop) {
  using Clock = std::chrono::steady_clock;
  std::uint32_t reported = ~0u;
  auto next_log = Clock::now() + std::chrono::seconds(5);
  while (!stop.load()) {
    const std::uint32_t k = waiting_clients(p);
    if (k >= n) return;
    if (k != reported) {
      notifier.status("waiting for clients: " + std::to_string(k) + " of " + std::to_string(n));
      reported = k;
    }
    if (Clock::now() >= next_log) {
      std::cerr << "geoposed replay: waiting for clients: " << k << " of " << n << " subscribed\n";
      next_log = Clock::now() + std::chrono::seconds(5);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

/// --linger: serve until every client has gone, at most `seconds`, or a signal.
void linger(const service::Publisher& p, double seconds, const std::atomic<bool>& stop) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!stop.load() && std::chrono::steady_clock::now() < end) {
    const service::PublisherStats s = p.stats();
    if (s.clients + s.gpsd_clients == 0) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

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
  o.pose_at_imu = a.imu_poses;
  o.pose_rate_hz = a.pose_rate_hz;
  if (!a.fusion_trace.empty()) o.fusion_trace = a.fusion_trace;
  if (!(a.linger_s >= 0)) {
    std::cerr << "geoposed replay: --linger: expected seconds >= 0\n";
    return 2;
  }
  try {
    // --config: the service's file. Session calibration wins; the file fills in what the
    // session lacks (and its origin when the session has none). Its socket/gpsd apply
    // unless --socket/--gpsd are given; replay serves only when one of them is set.
    service::PublisherConfig pc;
    pc.socket_path.clear();  // none unless given (--gpsd alone serves only gpsd)
    bool serve = !a.socket.empty() || !a.gpsd.empty();
    std::string log_level = "info";
    if (!a.config.empty()) {
      const app::Configuration config = app::load_configuration(a.config);  // read once
      const service::ServiceConfig& sc = config.service;
      const pipeline::PipelineConfig& pl = config.pipeline;
      log_level = sc.log_level;
      pc = sc.publisher;
      if (!sc.socket_given) pc.socket_path.clear();
      serve = serve || sc.socket_given || sc.gpsd_given;
      o.config_calibration = pl.calibration;
      o.config_origin = pl.origin;
      o.tune = [tuning = pl.fusion](fusion::EstimatorConfig& ec) { tuning.apply(ec); };
      o.slam_feedback = pl.slam_feedback;
      if (!pl.slam_enabled) o.slam = false;  // slam.enabled: false, as --no-slam
    }
    if (!a.socket.empty()) pc.socket_path = a.socket;
    if (!a.gpsd.empty()) pc.gpsd_address = a.gpsd;
    // A replay can run faster than the publisher: it waits for the publisher's loop
    // rather than lose poses in the hand-over (slow clients still lose their oldest).
    pc.block_when_full = true;
    if (!serve && (a.wait_clients > 0 || a.linger_s > 0)) {
      std::cerr << "geoposed replay: --wait-clients and --linger need --socket or --gpsd "
                   "(or service.socket/service.gpsd in --config)\n";
      return 2;
    }
    service::configure_logging(log_level);  // stderr (or the journal): stdout is the summary
    // SIGTERM / SIGINT / SIGHUP / SIGQUIT: stop reading (also while pacing), process what
    // was read, write the results, close the sockets (a second signal kills as usual).
    // SIGUSR1 / SIGUSR2: ignored. Before any thread is started.
    StopSignals signals(
        [](int sig) { std::cerr << "geoposed replay: " << signal_name(sig) << " ignored\n"; });
    o.stop = &signals.stop();
    o.warn = [](const std::string& message) {
      std::cerr << "geoposed replay: warning: " << message << '\n';
    };
    // --socket / --gpsd: serve clients exactly as the service does, while replaying.
    std::unique_ptr<service::Publisher> publisher;
    std::unique_ptr<PublishingSink> publishing;
    service::Notifier notifier;
    // Status for clients (geoposectl status) from the pipeline's counters, made by the
    // same StatusReporter as `run`'s: the fusion thread keeps the board up to date.
    pipeline::StatusBoard status_board;
    std::unique_ptr<app::PeriodicStatus> status;
    if (serve) {
      const SessionLayout layout = open_session(o.session);  // fail before serving
      pc.software_version = GEOPOSED_VERSION;
      publisher = std::make_unique<service::Publisher>(pc);
      publisher->start();
      if (!publisher->socket_path().empty())
        std::cerr << "geoposed replay: serving poses on " << publisher->socket_path() << '\n';
      if (!publisher->gpsd_address().empty())
        std::cerr << "geoposed replay: gpsd endpoint on " << publisher->gpsd_address() << '\n';
      notifier.ready();  // the sockets serve from here on
      // Nothing is published before the clients asked for are there, so that each of
      // them gets the whole stream (origin and calibration included).
      if (a.wait_clients > 0)
        wait_for_clients(*publisher, notifier, a.wait_clients, signals.stop());
      const SessionCalibration cal =
          pipeline::merge_calibration(layout.metadata.calibration, o.config_calibration);
      if (cal.cam0) publisher->publish(*cal.cam0);
      publishing = std::make_unique<PublishingSink>(
          *publisher, notifier, layout.metadata.origin ? layout.metadata.origin : o.config_origin);
      o.extra_sinks.push_back(publishing.get());
      o.extra_slam_sinks.push_back(publishing.get());
      notifier.status("replaying " + a.session);
      o.status = &status_board;
      status = std::make_unique<app::PeriodicStatus>(
          *publisher, status_board,
          app::StatusReporter(
              app::replay_sensors(layout.has(StreamId::kImu0), layout.has(StreamId::kMag0),
                                  layout.has(StreamId::kGnss0), layout.has(StreamId::kPps0)),
              std::chrono::steady_clock::now()),
          pc.status_period_s);
    }
    std::unique_ptr<LatencyTrace> trace;
    if (!a.latency_trace.empty()) {
      trace = std::make_unique<LatencyTrace>();
      // before the publishing sink: it stamps the pose as it is handed over
      o.extra_sinks.insert(o.extra_sinks.begin(), trace.get());
      o.on_enqueue = [t = trace.get()](const Sample& s) { t->on_enqueue(s); };
    }
    // Progress lines on a terminal (not --quiet): session time read, of how much, speed.
    cli::Progress progress("geoposed replay", cli::progress_wanted(a.quiet), std::cerr);
    std::unique_ptr<ReplayProgress> replay_progress;
    if (progress.enabled()) {
      replay_progress =
          std::make_unique<ReplayProgress>(progress, session_end_ns(open_session(o.session)));
      o.on_enqueue = [p = replay_progress.get(), trace = std::move(o.on_enqueue)](const Sample& s) {
        if (trace) trace(s);
        p->on_sample(s);
      };
    }
    const pipeline::ReplayResult r = pipeline::run_replay(o);
    if (signals.stopped())
      std::cerr << "geoposed replay: stopped by a signal (" << signal_name(signals.signal())
                << "); the results cover the samples read\n";
    if (trace) trace->write(a.latency_trace);
    if (status) status->stop();  // publishes the final status
    if (publisher) {
      notifier.status("replay finished");
      if (a.linger_s > 0) linger(*publisher, a.linger_s, signals.stop());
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
  cmd->add_flag("--imu-poses", args->imu_poses,
                "Also output the fused body pose at every IMU sample (filter.tum and the "
                "POSE stream), not only at camera frames and GNSS fixes");
  cmd->add_option("--pose-rate", args->pose_rate_hz,
                  "Also output the fused body pose at HZ on the session clock (filter.tum "
                  "and the POSE stream), also where there are neither frames nor fixes "
                  "(0: off, the default)")
      ->check(CLI::Range(0.0, 10000.0));
  cmd->add_option("--wait-clients", args->wait_clients,
                  "With --socket/--gpsd: serve, but start replaying only once N clients "
                  "are there (pose socket: subscribed; gpsd: ?WATCH enabled), so that each "
                  "gets the whole stream");
  cmd->add_option("--linger", args->linger_s,
                  "With --socket/--gpsd: after the replay, keep serving until every client "
                  "has disconnected, for at most S seconds");
  cmd->add_option("--fusion-trace", args->fusion_trace,
                  "Write FILE (CSV, one row per GNSS fix): the filter's yaw and sigma, the "
                  "yaw GSF's, the magnetometer calibration's state and the yaw resets "
                  "(for tuning; docs/fusion.md)");
  cmd->add_option("--latency-trace", args->latency_trace,
                  "Write FILE (CSV t_ns,enqueued_ns,pose_ns, CLOCK_MONOTONIC): when each "
                  "IMU sample entered the pipeline and when its pose was handed to the "
                  "publisher");
  cmd->add_flag("-q,--quiet", args->quiet,
                "No progress lines (they go to stderr once a second when it is a terminal)");
  cmd->callback([args, &exit_code] { exit_code = run_replay_command(*args); });
}

}  // namespace geoposed::commands
