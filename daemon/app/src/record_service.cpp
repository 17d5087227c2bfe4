#include "geoposed/app/record_service.hpp"

#include <signal.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <opencv2/core/mat.hpp>

#include "geoposed/app/configuration.hpp"
#include "geoposed/app/live_drivers.hpp"
#include "geoposed/app/signals.hpp"
#include "geoposed/core/error.hpp"
#include "geoposed/fusion/imu_propagator.hpp"
#include "geoposed/recorder/recording.hpp"
#include "geoposed/service/logging.hpp"

namespace geoposed::app {
namespace {

using Clock = std::chrono::steady_clock;

/// The estimator's default IMU noise model (fusion's ImuNoiseDensities defaults), what
/// `run` uses without calibration.imu0; update_rate from the configured sampling rate.
ImuNoiseModel default_imu_model(double rate_hz) {
  ImuNoiseModel m;
  m.update_rate_hz = rate_hz > 0 ? rate_hz : 200.0;
  const fusion::ImuNoiseDensities d;
  m.gyroscope_noise_density = d.gyro_noise;
  m.gyroscope_random_walk = d.gyro_random_walk;
  m.accelerometer_noise_density = d.accel_noise;
  m.accelerometer_random_walk = d.accel_random_walk;
  return m;
}

}  // namespace

SessionMetadata recording_metadata(const pipeline::PipelineConfig& config,
                                   const std::filesystem::path& config_file,
                                   std::vector<std::string>* warnings) {
  const pipeline::DevicesConfig& dev = config.devices;
  SessionMetadata m;
  m.name = "geoposed record";
  m.origin = config.origin;
  m.calibration = config.calibration;
  SessionCalibration& c = m.calibration;
  const auto warn = [&](const std::string& w) {
    if (warnings) warnings->push_back(w);
  };
  if (dev.gnss0 && !c.gnss0) {
    c.gnss0 = GnssCalibration{};
    warn("no calibration.gnss0: session.yaml says the antenna is at the IMU (p_imu_antenna = 0)");
  }
  if (dev.imu0 && !c.imu0) {
    c.imu0 = default_imu_model(dev.imu0->sampling_frequency_hz);
    warn("no calibration.imu0: session.yaml gets the estimator's default IMU noise model");
  }
  // An IMU with a magnetometer delivers mag0 samples too.
  if ((dev.mag0 || dev.imu0) && !c.mag0) c.mag0 = MagCalibration{};
  if (dev.cam0 && !c.cam0)
    throw InputError(config_file,
                     "calibration.cam0: missing: a recorded camera needs its intrinsics in "
                     "session.yaml (calibration: {cam0: {...}} or {camchain: FILE})");
  return m;
}

RecordService::RecordService(RecordServiceOptions options) : options_(std::move(options)) {}

RecordResult RecordService::run() {
  // First: threads started below inherit the blocked mask.
  SignalFd signals({SIGTERM, SIGINT, SIGQUIT, SIGHUP});
  const Configuration config = load_configuration(options_.config);
  service::configure_logging(config.service.log_level);
  const pipeline::DevicesConfig& dev = config.pipeline.devices;
  if (!dev.gnss0 && !dev.imu0 && !dev.mag0 && !dev.cam0)
    throw InputError(options_.config, "no devices: configure devices.gnss0 and/or devices.imu0");
  if (options_.duration_s && !(*options_.duration_s > 0))
    throw InputError(options_.config, "--duration: must be > 0");
  std::vector<std::string> warnings;
  recorder::SessionRecorderConfig rc;
  rc.metadata = recording_metadata(config.pipeline, options_.config, &warnings);
  rc.sync = true;
  for (const std::string& w : warnings) spdlog::warn("{}", w);
  if (std::filesystem::exists(options_.out / "session.yaml"))
    throw InputError(options_.out / "session.yaml", "exists: --out must not hold a session");

  recorder::Recording recording(
      std::make_unique<recorder::SessionRecorder>(options_.out, std::move(rc)));
  LiveDriverCallbacks cb;
  cb.on_sample = [&recording](Sample s) { recording.offer(std::move(s)); };
  if (dev.cam0)
    cb.on_image = [&recording](const CameraFrame& f, const cv::Mat& image) {
      recording.offer(f, image);
    };
  LiveDrivers drivers(dev, options_.config, std::move(cb));
  recording.start();
  drivers.start();
  const auto started = Clock::now();
  spdlog::info("recording {} into {}{}", drivers.names(), options_.out.string(),
               options_.duration_s ? " for " + std::to_string(*options_.duration_s) + " s" : "");
  std::optional<Clock::time_point> end;
  if (options_.duration_s)
    end = started + std::chrono::duration_cast<Clock::duration>(
                        std::chrono::duration<double>(*options_.duration_s));
  std::string why = "stopped";
  for (;;) {
    int wait_ms = 100;  // the recording's failure is seen within this
    if (end) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(*end - Clock::now()).count();
      if (left <= 0) {
        why = "duration reached";
        break;
      }
      wait_ms = static_cast<int>(std::min<std::int64_t>(wait_ms, left));
    }
    const int sig = signals.wait(wait_ms);
    if (sig != 0) {
      why = signal_name(sig);
      break;
    }
    if (recording.failed()) {
      why = "write error";
      break;
    }
  }
  spdlog::info("{}: stopping the recording", why);
  drivers.stop();
  const bool ok = recording.stop();
  const recorder::RecordingStats st = recording.stats();
  const double wall_s = std::chrono::duration<double>(Clock::now() - started).count();

  nlohmann::ordered_json j;
  j["session"] = options_.out.string();
  j["ok"] = ok;
  if (!st.error.empty()) j["error"] = st.error;
  j["stopped_by"] = why;
  j["wall_time_s"] = wall_s;
  nlohmann::ordered_json streams = nlohmann::ordered_json::object();
  std::uint64_t rows = 0, dropped = 0;
  for (StreamId id : kAllStreams) {
    const int i = static_cast<int>(id);
    if (st.offered[i] == 0 && st.counts.rows[i] == 0) continue;
    streams[folder_name(id)] = {
        {"rows", st.counts.rows[i]}, {"offered", st.offered[i]}, {"dropped", st.dropped[i]}};
    rows += st.counts.rows[i];
    dropped += st.dropped[i];
  }
  j["streams"] = streams;
  j["rows"] = rows;
  j["images"] = st.counts.images;
  j["dropped"] = dropped;
  j["flushes"] = st.counts.flushes;
  j["origin_source"] = recorder::to_string(st.origin_source);
  if (st.origin)
    j["origin"] = {{"latitude_deg", st.origin->latitude_deg},
                   {"longitude_deg", st.origin->longitude_deg},
                   {"height_m", st.origin->height_m}};
  spdlog::info("recorded {} rows, {} images, {} dropped into {}", rows, st.counts.images, dropped,
               options_.out.string());
  if (!ok) spdlog::error("the recording failed: {}", st.error);
  return RecordResult{ok ? 0 : 1, j.dump()};
}

}  // namespace geoposed::app
