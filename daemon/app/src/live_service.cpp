#include "geoposed/app/live_service.hpp"

#include <signal.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdlib>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <vector>

#include "geoposed/app/calibration_keeper.hpp"
#include "geoposed/app/configuration.hpp"
#include "geoposed/app/live_drivers.hpp"
#include "geoposed/app/publishing_sink.hpp"
#include "geoposed/app/record_service.hpp"
#include "geoposed/app/reload.hpp"
#include "geoposed/app/service_recorder.hpp"
#include "geoposed/app/signals.hpp"
#include "geoposed/app/status_reporter.hpp"
#include "geoposed/core/error.hpp"
#include "geoposed/core/magnetic_model.hpp"
#include "geoposed/pipeline/live.hpp"
#include "geoposed/service/logging.hpp"
#include "geoposed/service/notifier.hpp"
#include "geoposed/service/publisher.hpp"

namespace geoposed::app {
namespace {

using Clock = std::chrono::steady_clock;

std::int64_t unix_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

/// The magnetometer whose calibration is kept: mag0, else the IMU's own (imu0).
std::string mag_device(const pipeline::DevicesConfig& dev) {
  const pipeline::IioDeviceConfig* d = dev.mag0 ? &*dev.mag0 : dev.imu0 ? &*dev.imu0 : nullptr;
  if (!d) return "none";
  return mag_device_id(dev.mag0 ? "mag0" : "imu0", d->device, d->name, d->sysfs);
}

/// The earliest date a live receiver can mean (see start_pipeline).
constexpr drivers::nmea::UtcDate kWeekRolloverFloor{2020, 1, 1};

service::PublisherLimits limits_of(const service::PublisherConfig& p) {
  return {p.gpsd_rate_hz, p.client_queue_frames, p.status_period_s};
}

}  // namespace

struct LiveService::Impl {
  LiveServiceOptions options;
  std::optional<ConfigReloader> config;
  std::unique_ptr<service::Publisher> publisher;
  service::Notifier notifier;
  std::unique_ptr<PublishingSink> publishing;
  std::unique_ptr<pipeline::LivePipeline> live;
  std::unique_ptr<LiveDrivers> drivers;
  std::unique_ptr<ServiceRecorder> recorder;  // the tap between drivers and pipeline
  std::optional<CalibrationKeeper> keeper;
  std::optional<StatusReporter> reporter;
  std::string last_state;

  const Configuration& running() const { return config->running(); }

  void start_publisher() {
    service::PublisherConfig pc = running().service.publisher;
    if (!options.socket.empty()) pc.socket_path = options.socket;
    if (!options.gpsd.empty()) pc.gpsd_address = options.gpsd;
    pc.software_version = options.software_version;
    pc.record_handler = [this](service::RecordCommand c,
                               std::function<void(service::RecordOutcome)> reply) {
      recorder->request(std::move(c), std::move(reply));  // the recorder's thread answers
    };
    publisher = std::make_unique<service::Publisher>(pc);
    publisher->start();
    spdlog::info("serving on {}{}", publisher->socket_path(),
                 publisher->gpsd_address().empty() ? "" : ", gpsd on " + publisher->gpsd_address());
    const pipeline::PipelineConfig& p = running().pipeline;
    if (p.calibration.cam0) publisher->publish(*p.calibration.cam0);
    publishing = std::make_unique<PublishingSink>(*publisher, notifier, p.origin);
  }

  void start_pipeline() {
    const pipeline::PipelineConfig& p = running().pipeline;
    pipeline::LiveOptions lo;
    lo.stage.calibration = p.calibration;
    lo.stage.origin = p.origin;
    // The stored magnetometer calibration (state directory) is the online fit's prior.
    // The host's date, for the magnetic model's declination when the receiver gives none.
    const double host_year = decimal_year_of_unix_ns(
        std::chrono::duration_cast<std::chrono::nanoseconds>(
            std::chrono::system_clock::now().time_since_epoch())
            .count());
    lo.stage.tune = [tuning = p.fusion, k = &*keeper, host_year](fusion::EstimatorConfig& ec) {
      tuning.apply(ec);
      k->seed(ec);
      ec.mag.model_decimal_year = host_year;
    };
    lo.stage.origin_source = pipeline::OriginSource::kConfig;
    // A receiver with the GPS week-rollover bug dates its fixes 1024 weeks early; live,
    // any date before the last rollover (April 2019) is such a date (replay does not
    // move dates: a recorded session may be old).
    lo.stage.nmea.week_rollover_floor = kWeekRolloverFloor;
    lo.stage.pose_at_imu = true;  // body poses at the IMU rate (clients decimate: --max-rate)
    lo.sinks = {publishing.get()};
    lo.on_progress = [this] { notifier.watchdog(); };  // the fusion thread's progress
    if (slam_wanted()) {
      // SLAM on its own thread (docs/service.md, "SLAM in the service"): frames it cannot
      // take in time are dropped and counted, the filter never waits for it.
      pipeline::LiveSlamOptions so;
      so.queue_frames = p.slam_queue_frames;
      so.vision_only_start = !p.devices.gnss0;  // as replay: without a receiver, no priors
      so.feedback = p.slam_feedback;
      so.sinks = {publishing.get()};
      so.warn = [](const std::string& m) { spdlog::warn("{}", m); };
      lo.slam = so;
    } else if (p.devices.cam0 && !p.slam_enabled) {
      spdlog::info("SLAM off (slam.enabled: false): cam0's frames get the filter's camera pose");
    }
    live = std::make_unique<pipeline::LivePipeline>(lo);
    if (live->slam_running())
      spdlog::info("SLAM on cam0 (at most {} frames waiting; feedback {})", p.slam_queue_frames,
                   p.slam_feedback.enabled ? "on" : "off");
    live->start();
  }

  /// SLAM is asked for: cam0 configured and slam.enabled (it runs if cam0 is calibrated).
  bool slam_wanted() const {
    const pipeline::PipelineConfig& p = running().pipeline;
    return p.devices.cam0.has_value() && p.slam_enabled;
  }

  void start() {
    config.emplace(options.config, load_configuration(options.config), !options.socket.empty(),
                   !options.gpsd.empty());
    service::configure_logging(running().service.log_level);
    const pipeline::DevicesConfig& dev = running().pipeline.devices;
    if (!dev.gnss0 && !dev.imu0 && !dev.mag0 && !dev.cam0)
      throw InputError(options.config, "no devices: configure devices.gnss0 and/or devices.imu0");
    const SessionCalibration& cal = running().pipeline.calibration;
    if (dev.imu0 && !cal.imu0)
      spdlog::warn("no calibration.imu0: using the estimator's default IMU noise model");
    if (dev.gnss0 && !cal.gnss0)
      spdlog::warn("no calibration.gnss0: antenna assumed at the IMU (p_imu_antenna = 0)");
    CalibrationKeeperOptions ko;
    ko.directory =
        state_directory(std::getenv("STATE_DIRECTORY"), running().service.state_directory);
    ko.device = mag_device(dev);
    if (!ko.directory)
      spdlog::info(
          "no state directory ($STATE_DIRECTORY, service.state_directory): the "
          "magnetometer calibration is not kept across restarts");
    keeper.emplace(ko);
    make_recorder();
    start_publisher();
    start_pipeline();
    // Every sample goes to the recorder's tap (a no-op unless a recording runs), then to
    // the pipeline. cam0: frames go to the fusion stage (the filter's camera pose at each
    // exposure is published) and, with SLAM, on to SLAM with their image; the images are
    // decoded only when something uses them: SLAM, or a `record:` section (to record them).
    LiveDriverCallbacks cb;
    cb.on_sample = [this](Sample s) {
      recorder->offer(s);
      live->offer(std::move(s));
    };
    const bool record_images = running().record.given;
    const bool slam_images = live->slam_running();
    if (dev.cam0 && (record_images || slam_images))
      cb.on_image = [this, record_images, slam_images](const CameraFrame& f,
                                                       const cv::Mat& image) {
        if (record_images) recorder->offer(f, image);
        if (slam_images)
          live->offer(f, std::make_shared<const cv::Mat>(image));  // shares the pixels
        else
          live->offer(f);
      };
    drivers = std::make_unique<LiveDrivers>(dev, options.config, std::move(cb));
    if (dev.cam0 && !cal.cam0)
      spdlog::warn("no calibration.cam0: camera poses assume the camera at the IMU (T_cam_imu = I)");
    reporter.emplace(drivers->sensors(), Clock::now(), &*keeper);
    recorder->start();  // (record.start: the recording begins before the first sample)
    drivers->start();
    notifier.ready();
    spdlog::info("running: {}{}{}{}", dev.gnss0 ? "gnss0 " : "", dev.imu0 ? "imu0 " : "",
                 dev.mag0 ? "mag0 " : "", dev.cam0 ? "cam0" : "");
  }

  void make_recorder() {
    const Configuration& c = running();
    ServiceRecorderOptions ro;
    ro.config = c.record;
    ro.config_file = options.config;
    ro.metadata = [pipeline = c.pipeline, file = options.config] {
      std::vector<std::string> warnings;
      SessionMetadata m = recording_metadata(pipeline, file, &warnings);
      for (const std::string& w : warnings) spdlog::warn("recording: {}", w);
      return m;
    };
    std::string names;
    for (const auto& [on, name] : {std::pair{c.pipeline.devices.gnss0.has_value(), "gnss0"},
                                   {c.pipeline.devices.pps0.has_value(), "pps0"},
                                   {c.pipeline.devices.imu0.has_value(), "imu0"},
                                   {c.pipeline.devices.mag0.has_value(), "mag0"},
                                   {c.pipeline.devices.cam0.has_value() && c.record.given, "cam0"}})
      if (on) names += (names.empty() ? "" : " ") + std::string(name);
    ro.devices = names;
    if (c.pipeline.devices.cam0 && !c.record.given)
      spdlog::info(
          "cam0 is not recorded by geoposectl record (no record: section)");
    recorder = std::make_unique<ServiceRecorder>(std::move(ro));
  }

  /// SIGHUP: what can change at run time is applied; a broken file changes nothing.
  void reload() {
    notifier.reloading();
    const ReloadResult r = config->reload();
    if (!r.loaded) {
      spdlog::error("reload: {}; keeping the running configuration", r.error);
    } else {
      publisher->set_limits(limits_of(running().service.publisher));
      // Logged at the old level, then the new one applies (so lowering it is seen too).
      spdlog::info("reload: applied: {}; needs a restart (not applied): {}",
                   join_or_nothing(r.applied), join_or_nothing(r.needs_restart));
      if (r.log_level_changed)
        spdlog::set_level(spdlog::level::from_str(running().service.log_level));
    }
    notifier.ready();
  }

  void publish_status() {
    const pipeline::LiveStats stats = live->stats();
    const auto now = Clock::now();
    keeper->observe(stats.mag_calibration, now, unix_now_ns());
    service::StatusReport st = reporter->report(stats, now);
    st.recording = recorder->report();
    publisher->publish(st);
    const std::string line = StatusReporter::summary(st);
    notifier.status(line);
    spdlog::debug("status: {}", line);
    const std::string state = st.state.substr(0, st.state.find(','));
    if (state != last_state) {
      last_state = state;
      spdlog::info("state: {}", last_state);
    }
  }

  bool stopped = false;
  void stop() {
    if (stopped) return;
    stopped = true;
    notifier.stopping();
    if (drivers) drivers->stop();
    if (recorder) recorder->stop();  // the recording closed; answers every request
    if (live) live->stop();
    if (live && keeper) keeper->flush(live->stats().mag_calibration, unix_now_ns());
    if (publisher) publisher->stop();
  }
};

LiveService::LiveService(LiveServiceOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->options = std::move(options);
}

LiveService::~LiveService() {
  if (impl_) impl_->stop();
}

int LiveService::run() {
  // Blocked for the whole process and read from a signalfd: SIGTERM, SIGINT, SIGQUIT stop
  // (with the cleanup: socket removed, STOPPING=1), SIGHUP reloads, SIGUSR1/SIGUSR2 are
  // ignored with a log line (none of them kills the service without its cleanup).
  // First: threads started below inherit the mask.
  SignalFd signals({SIGTERM, SIGINT, SIGQUIT, SIGHUP, SIGUSR1, SIGUSR2});
  Impl& s = *impl_;
  s.start();
  auto next_status = Clock::now();
  for (;;) {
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
      s.reload();
      continue;
    }
    if (Clock::now() < next_status) continue;
    next_status = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                                     s.running().service.publisher.status_period_s));
    s.publish_status();
  }
  s.stop();
  const pipeline::LiveStats ls = s.live->stats();
  spdlog::info("stopped: {} IMU samples, {} NMEA sentences, {} fixes, {} poses",
               ls.stage.imu_samples, ls.stage.nmea_sentences, ls.stage.gnss_fixes_with_position,
               ls.stage.filter_poses);
  return 0;
}

}  // namespace geoposed::app
