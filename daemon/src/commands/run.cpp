// `geoposed run --config FILE [--gpsd ADDR] [--socket PATH]`: the live service.
//
//   GnssDriver (serial NMEA + PPS) ─┐
//   IioImuDriver imu0, mag0 ────────┴─ offer() ─► LivePipeline: queue ─► FusionStage
//                                                    ─► PublishingSink ─► Publisher
//   main thread: signalfd (SIGTERM/SIGINT/SIGQUIT stop, SIGHUP reload, SIGUSR1/2
//                ignored) + periodic status
//
// Signals are blocked in every thread (before any is started) and read from a
// signalfd by the main thread: no work happens in a signal handler.

#include <fmt/format.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include "commands.hpp"
#include "geoposed/core/error.hpp"
#include "geoposed/drivers/gnss_driver.hpp"
#include "geoposed/drivers/gpiod_pps_source.hpp"
#include "geoposed/drivers/iio_imu_driver.hpp"
#include "geoposed/pipeline/live.hpp"
#include "geoposed/pipeline/pipeline_config.hpp"
#include "geoposed/service/config.hpp"
#include "geoposed/service/logging.hpp"
#include "geoposed/service/notifier.hpp"
#include "geoposed/service/publisher.hpp"
#include "publishing_sink.hpp"
#include "signals.hpp"

namespace geoposed::commands {
namespace {

using Clock = std::chrono::steady_clock;

struct RunArgs {
  std::string config;
  std::string gpsd;
  std::string socket;
};

/// The configuration as loaded, plus the raw sections that need a restart to change.
struct Loaded {
  service::ServiceConfig service;
  pipeline::PipelineConfig pipeline;
  std::string restart_sections;  ///< YAML dump of devices, calibration, origin, fusion
};

Loaded load(const std::string& file) {
  Loaded l;
  l.service = service::load_service_config(file);
  l.pipeline = pipeline::load_pipeline_config(file);
  std::ifstream in(file);
  std::stringstream ss;
  ss << in.rdbuf();
  const YAML::Node root = YAML::Load(ss.str());  // parsed fine just above
  if (root.IsMap())
    for (const char* key : {"devices", "calibration", "origin", "fusion"})
      if (root[key]) l.restart_sections += std::string(key) + ": " + YAML::Dump(root[key]) + "\n";
  return l;
}

service::PublisherLimits limits_of(const service::PublisherConfig& p) {
  return {p.gpsd_rate_hz, p.client_queue_frames, p.status_period_s};
}

/// SIGHUP: re-reads the file and applies what can change at run time: logging.level,
/// service.gpsd_rate_hz, client_queue, status_period_s. Logs what was applied and what
/// needs a restart. A file that no longer loads changes nothing.
void reload(const RunArgs& args, Loaded& current, service::Publisher& publisher) {
  Loaded next;
  try {
    next = load(args.config);
  } catch (const InputError& e) {
    spdlog::error("reload: {}; keeping the running configuration", e.what());
    return;
  } catch (const YAML::Exception& e) {
    spdlog::error("reload: {}: {}; keeping the running configuration", args.config, e.what());
    return;
  }
  std::vector<std::string> applied, restart;
  const bool level_changed = next.service.log_level != current.service.log_level;
  if (level_changed)
    applied.push_back("logging.level " + current.service.log_level + " -> " +
                      next.service.log_level);
  const service::PublisherConfig &a = current.service.publisher, &b = next.service.publisher;
  if (a.gpsd_rate_hz != b.gpsd_rate_hz) applied.push_back("service.gpsd_rate_hz");
  if (a.client_queue_frames != b.client_queue_frames) applied.push_back("service.client_queue");
  if (a.status_period_s != b.status_period_s) applied.push_back("service.status_period_s");
  publisher.set_limits(limits_of(b));
  if (a.socket_path != b.socket_path && args.socket.empty()) restart.push_back("service.socket");
  if (a.socket_mode != b.socket_mode) restart.push_back("service.socket_mode");
  if (a.socket_group != b.socket_group) restart.push_back("service.socket_group");
  if (a.gpsd_address != b.gpsd_address && args.gpsd.empty()) restart.push_back("service.gpsd");
  if (a.max_clients != b.max_clients) restart.push_back("service.max_clients");
  if (a.max_gpsd_clients != b.max_gpsd_clients) restart.push_back("service.max_gpsd_clients");
  if (a.idle_timeout_s != b.idle_timeout_s) restart.push_back("service.idle_timeout_s");
  if (current.restart_sections != next.restart_sections)
    restart.push_back("devices/calibration/origin/fusion");
  const auto join = [](const std::vector<std::string>& v) {
    std::string s;
    for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
    return s.empty() ? std::string("nothing") : s;
  };
  // Logged at the old level, then the new one applies (so lowering it is seen too).
  spdlog::info("reload: applied: {}; needs a restart (not applied): {}", join(applied),
               join(restart));
  if (level_changed) spdlog::set_level(spdlog::level::from_str(next.service.log_level));
  // What was not applied stays as it runs, so a later reload compares against that.
  current.service.log_level = next.service.log_level;
  current.service.publisher.gpsd_rate_hz = b.gpsd_rate_hz;
  current.service.publisher.client_queue_frames = b.client_queue_frames;
  current.service.publisher.status_period_s = b.status_period_s;
}

/// Counters of one sensor between two status reports, for its rate.
struct RateMeter {
  std::uint64_t last = 0;
  Clock::time_point at = Clock::now();
  double update(std::uint64_t now_count) {
    const auto now = Clock::now();
    const double dt = std::chrono::duration<double>(now - at).count();
    const double rate = dt > 0 ? static_cast<double>(now_count - last) / dt : 0.0;
    last = now_count;
    at = now;
    return rate;
  }
};

int run_service(const RunArgs& args) {
  // Blocked for the whole process and read from a signalfd: SIGTERM, SIGINT, SIGQUIT stop
  // (with the cleanup: socket removed, STOPPING=1), SIGHUP reloads, SIGUSR1/SIGUSR2 are
  // ignored with a log line (none of them kills the service without its cleanup).
  // First: threads started below inherit the mask.
  SignalFd signals({SIGTERM, SIGINT, SIGQUIT, SIGHUP, SIGUSR1, SIGUSR2});
  Loaded config = load(args.config);
  service::configure_logging(config.service.log_level);
  const pipeline::DevicesConfig& dev = config.pipeline.devices;
  if (!dev.gnss0 && !dev.imu0 && !dev.mag0)
    throw InputError(args.config, "no devices: configure devices.gnss0 and/or devices.imu0");
  const SessionCalibration& cal = config.pipeline.calibration;
  if (dev.imu0 && !cal.imu0)
    spdlog::warn("no calibration.imu0: using the estimator's default IMU noise model");
  if (dev.gnss0 && !cal.gnss0)
    spdlog::warn("no calibration.gnss0: antenna assumed at the IMU (p_imu_antenna = 0)");

  // Publishing.
  service::PublisherConfig pc = config.service.publisher;
  if (!args.socket.empty()) pc.socket_path = args.socket;
  if (!args.gpsd.empty()) pc.gpsd_address = args.gpsd;
  pc.software_version = GEOPOSED_VERSION;
  service::Publisher publisher(pc);
  publisher.start();
  spdlog::info("serving on {}{}", publisher.socket_path(),
               publisher.gpsd_address().empty() ? "" : ", gpsd on " + publisher.gpsd_address());
  service::Notifier notifier;
  if (cal.cam0) publisher.publish(*cal.cam0);
  PublishingSink publishing(publisher, notifier, config.pipeline.origin);

  // Fusion.
  pipeline::LiveOptions lo;
  lo.stage.calibration = cal;
  lo.stage.origin = config.pipeline.origin;
  lo.stage.tune = [tuning = config.pipeline.fusion](fusion::EstimatorConfig& ec) {
    tuning.apply(ec);
  };
  lo.stage.origin_source = pipeline::OriginSource::kConfig;
  lo.stage.pose_at_imu = true;  // body poses at the IMU rate (clients decimate: --max-rate)
  lo.sinks = {&publishing};
  lo.on_progress = [&notifier] { notifier.watchdog(); };  // the fusion thread's progress
  pipeline::LivePipeline live(lo);
  live.start();

  // Drivers.
  std::unique_ptr<drivers::GnssDriver> gnss;
  if (dev.gnss0) {
    drivers::GnssDriverConfig gc;
    gc.serial.path = dev.gnss0->device;
    gc.serial.baud = dev.gnss0->baud;
    gc.serial.rtscts = dev.gnss0->rtscts;
    std::unique_ptr<drivers::PpsSource> pps;
    if (dev.pps0) {
      auto gpio = std::make_unique<drivers::GpiodPpsSource>(
          drivers::GpiodPpsConfig{dev.pps0->chip, dev.pps0->line, dev.pps0->active_low});
      if (!gpio->open()) throw std::runtime_error("devices.pps0: " + gpio->last_error());
      pps = std::move(gpio);
    }
    drivers::GnssDriverCallbacks cb;
    cb.on_sentence = [&live](const NmeaSentence& s) { live.offer(s); };
    cb.on_pps = [&live](const PpsEdge& e) { live.offer(e); };
    gnss = std::make_unique<drivers::GnssDriver>(gc, cb, std::move(pps));
  }
  struct Iio {
    std::string label;
    std::unique_ptr<drivers::IioImuDriver> driver;
  };
  std::vector<Iio> iio;
  const auto make_iio = [&](const pipeline::IioDeviceConfig& c, const std::string& label) {
    drivers::IioDriverConfig ic;
    ic.label = label;
    ic.sampling_frequency_hz = c.sampling_frequency_hz;
    ic.buffer_length = c.buffer_length;
    if (!c.sysfs.empty()) {
      ic.paths = {c.sysfs, c.dev};
    } else {
      const auto found = drivers::find_iio_device(c.device, c.name);
      if (!found)
        throw InputError(args.config, "devices." + label + ": no IIO device named '" + c.name +
                                          "' in /sys/bus/iio/devices");
      ic.paths = *found;
      if (!c.dev.empty()) ic.paths.dev = c.dev;
    }
    drivers::IioDriverCallbacks cb;
    if (label == "imu0") cb.on_imu = [&live](const ImuSample& s) { live.offer(s); };
    cb.on_mag = [&live](const MagSample& s) { live.offer(s); };
    iio.push_back({label, std::make_unique<drivers::IioImuDriver>(ic, cb)});
  };
  if (dev.imu0) make_iio(*dev.imu0, "imu0");
  if (dev.mag0) make_iio(*dev.mag0, "mag0");
  if (gnss) gnss->start();
  for (Iio& d : iio) d.driver->start();

  notifier.ready();
  spdlog::info("running: {}{}{}", dev.gnss0 ? "gnss0 " : "", dev.imu0 ? "imu0 " : "",
               dev.mag0 ? "mag0" : "");

  // Main loop: signals and the periodic status.
  RateMeter imu_rate, mag_rate, nmea_rate, pps_rate;
  auto next_status = Clock::now();
  std::string last_state;
  for (;;) {
    const double period_s = config.service.publisher.status_period_s;
    const int wait_ms = static_cast<int>(std::max<std::int64_t>(
        0,
        std::chrono::duration_cast<std::chrono::milliseconds>(next_status - Clock::now()).count()));
    const int sig = signals.wait(wait_ms);
    if (sig == SIGTERM || sig == SIGINT || sig == SIGQUIT) {
      spdlog::info("{}: stopping", signal_name(sig));
      break;
    }
    if (sig == SIGUSR1 || sig == SIGUSR2) {
      spdlog::info("{}: ignored", signal_name(sig));
      continue;
    }
    if (sig == SIGHUP) {
      notifier.reloading();
      reload(args, config, publisher);
      notifier.ready();
      continue;
    }
    if (Clock::now() < next_status) continue;
    next_status = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                     std::chrono::duration<double>(period_s));
    const pipeline::LiveStats ls = live.stats();
    service::StatusReport st;
    st.filter_initialised = ls.filter_initialised;
    st.state = !ls.origin_known         ? "waiting for a GNSS fix"
               : !ls.filter_initialised ? "initialising the filter"
                                        : "tracking";
    st.state += ", " + std::to_string(ls.stage.gnss_fixes_with_position) + " fixes";
    const auto sensor = [&](const std::string& name, int kind, RateMeter& m, std::uint64_t errors) {
      st.sensors.push_back({name, m.update(ls.offered[static_cast<std::size_t>(kind)]),
                            ls.offered[static_cast<std::size_t>(kind)],
                            ls.dropped[static_cast<std::size_t>(kind)], errors});
    };
    if (gnss) {
      const auto ps = gnss->parser_stats();
      sensor("gnss0", pipeline::LivePipeline::kNmea, nmea_rate, ps.rejected() + gnss->hangups());
      if (dev.pps0) sensor("pps0", pipeline::LivePipeline::kPps, pps_rate, 0);
    }
    for (const Iio& d : iio) {
      const drivers::IioDriverStats is = d.driver->stats();
      const std::uint64_t errors = is.bad_records + is.disconnects;
      if (d.label == "imu0") sensor("imu0", pipeline::LivePipeline::kImu, imu_rate, errors);
      if (d.label == "mag0") sensor("mag0", pipeline::LivePipeline::kMag, mag_rate, errors);
    }
    publisher.publish(st);
    std::string line = st.state;
    for (const auto& s : st.sensors)
      line += fmt::format(", {} {:.0f} Hz", s.name, s.rate_hz) +
              (s.dropped ? fmt::format(" ({} dropped)", s.dropped) : "");
    notifier.status(line);
    spdlog::debug("status: {}", line);
    if (st.state.substr(0, st.state.find(',')) != last_state) {
      last_state = st.state.substr(0, st.state.find(','));
      spdlog::info("state: {}", last_state);
    }
  }

  // Stop: drivers first (joined), then the queue drains through fusion, then the
  // publisher delivers what is queued, closes and removes its socket.
  notifier.stopping();
  if (gnss) gnss->stop();
  for (Iio& d : iio) d.driver->stop();
  live.stop();
  publisher.stop();
  const pipeline::LiveStats ls = live.stats();
  spdlog::info("stopped: {} IMU samples, {} NMEA sentences, {} fixes, {} poses",
               ls.stage.imu_samples, ls.stage.nmea_sentences, ls.stage.gnss_fixes_with_position,
               ls.stage.filter_poses);
  return 0;
}

}  // namespace

void register_run(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<RunArgs>();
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
      exit_code = run_service(*args);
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
