#pragma once
// The pipeline's sections of the geoposed configuration file (systemd/geoposed.yaml):
// `devices:`, `calibration:`, `origin:`, `fusion:` (filter tuning) and `slam:` (feedback). The file is read
// once, by app::load_configuration (daemon/app), which hands each module its sections;
// `service:` and `logging:` are service::read_service_config's.
// An unknown key inside a section or a bad value is an InputError naming the file, line
// and key ("geoposed.yaml:12: devices.imu1: unknown key"; core/yaml.hpp's YamlDoc).
//
// Calibration is given either inline, with session.yaml's (Kalibr's) keys
//   calibration: {cam0: {...}, imu0: {...}, gnss0: {p_imu_antenna: [...]}, mag0: {...}}
// or as Kalibr output files (relative paths are relative to the configuration file)
//   calibration: {camchain: camchain.yaml, imu: imu.yaml, gnss0: {...}}
// (camchain: its `cam0` block; imu: `imu0:` as Kalibr writes it, or the flat imu.yaml
// Kalibr reads). A block given both ways is an error.
//
// Devices are described here, not opened: the run command turns them into drivers.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "geoposed/core/calibration.hpp"
#include "geoposed/core/geodesy.hpp"
#include "geoposed/core/yaml.hpp"
#include "geoposed/fusion/estimator_config.hpp"
#include "geoposed/pipeline/slam_feedback.hpp"

namespace geoposed::pipeline {

/// devices.gnss0: a serial NMEA receiver. `gnss0: /dev/ttyACM0` or
/// `{device: PATH, baud: N, rtscts: BOOL}`.
struct GnssDeviceConfig {
  std::string device;
  int baud = 9600;
  bool rtscts = false;
};

/// devices.pps0: a PPS GPIO line (libgpiod) for gnss0. `{chip: gpiochip0, line: 17,
/// active_low: false}`.
struct PpsDeviceConfig {
  std::string chip;
  unsigned line = 0;
  bool active_low = false;
};

/// devices.imu0 / devices.mag0: a Linux IIO device read through its buffer.
/// `imu0: iio:device0`, or a mapping with `device` (iio:deviceN) or `name` (the
/// device's sysfs `name`, for a stable choice), and optionally `sampling_frequency`
/// [Hz], `buffer_length` [scans], and `sysfs`/`dev` (the sysfs directory and
/// character device, overriding what `device` implies: for tests and odd systems).
struct IioDeviceConfig {
  std::string device;                ///< "iio:device0"; empty when chosen by name or sysfs
  std::string name;                  ///< match /sys/bus/iio/devices/*/name
  double sampling_frequency_hz = 0;  ///< 0: leave as the device has it
  unsigned buffer_length = 0;        ///< 0: leave as the device has it
  std::filesystem::path sysfs;       ///< explicit sysfs directory
  std::filesystem::path dev;         ///< explicit character device
};

/// devices.cam0: a V4L2 camera. `cam0: /dev/video0` (or a /dev/v4l/by-id/ symlink, stable
/// across replugs), or a mapping with `device` and optionally `format` (GREY, YUYV or
/// MJPEG; default: the first of those the camera offers), `width` + `height` [px],
/// `rate_hz`, `buffers` (the mmap ring, default 4) and `exposure_ms` (the exposure time
/// for mid-exposure stamps, when the camera does not report V4L2_CID_EXPOSURE_ABSOLUTE).
struct CameraDeviceConfig {
  std::string device;
  std::string format;  ///< "GREY", "YUYV", "MJPEG"; empty: the first offered
  int width = 0, height = 0;
  double rate_hz = 0;
  unsigned buffers = 4;
  std::optional<double> exposure_ms;
};

struct DevicesConfig {
  std::optional<GnssDeviceConfig> gnss0;
  std::optional<PpsDeviceConfig> pps0;
  std::optional<IioDeviceConfig> imu0;
  std::optional<IioDeviceConfig> mag0;
  std::optional<CameraDeviceConfig> cam0;
};

/// fusion: tuning on top of the estimator's defaults (docs/fusion.md, "Tuning"); only the
/// keys given change anything.
///   fusion:
///     magnetometer: {enabled: BOOL, max_rate_hz: F, heading_sigma_deg: F, field_from_model: BOOL,
///                    field_prior: BOOL, local_anomaly_uT: F, local_anomaly_deg: F, ...}
///     gnss: {error_correlation_s: F, velocity_sigma_mps: F, use_velocity: BOOL}
///     zupt: {enabled: BOOL}
///     init: {assume_forward: BOOL, gsf_max_sigma_deg: F}
///     history_s: F
struct FusionTuning {
  std::optional<bool> mag_enabled, mag_calibrate;
  std::optional<double> mag_max_rate_hz, mag_heading_sigma_deg;
  std::optional<double> mag_norm_tolerance, mag_inclination_tolerance_deg;
  std::optional<bool> mag_field_from_model, mag_field_prior;
  std::optional<double> mag_local_anomaly_uT, mag_local_anomaly_deg;
  std::optional<double> gnss_error_correlation_s, gnss_velocity_sigma_mps;
  std::optional<bool> gnss_use_velocity;
  std::optional<double> gnss_sigma_scale;
  std::optional<bool> zupt_enabled;
  std::optional<bool> init_assume_forward;
  std::optional<double> init_gsf_max_sigma_deg;
  /// fusion.init: the yaw GSF's gyro-bias model (YawGsfConfig; 0 turns a part off).
  std::optional<double> gsf_yaw_rate_bias_sigma_deg_s, gsf_yaw_noise_deg_s, gsf_tilt_bias_gain;
  std::optional<double> history_s;

  /// Sets the given values in `c`.
  void apply(fusion::EstimatorConfig& c) const;
};

/// slam: SLAM in `geoposed run`, and its camera poses fed back into the filter
/// (docs/slam.md, "Feedback"; docs/service.md, "SLAM in the service").
///   slam:
///     enabled: BOOL                   (default true: run runs SLAM when cam0 is configured
///                                      and calibrated; false: fusion only, also for
///                                      replay --config, as --no-slam)
///     queue_frames: N                 (run: frames waiting for SLAM at most, default 8;
///                                      more are dropped and counted)
///     feedback: BOOL                  (default false)
///     feedback_mode: orientation|pose (default orientation)
///     feedback_delay_s: F             (D, default 0.5; below fusion.history_s)
///     feedback_period_s: F            (at most one pose per period, default 1; 0: every frame)
///     feedback_sigma_deg: F           (orientation sigma, default 1)
///     feedback_sigma_m: F             (pose mode: position sigma, default 0.05)
///     feedback_prior_share: F         (share of the filter's covariance added, default 1)
struct PipelineConfig {
  DevicesConfig devices;
  SessionCalibration calibration;  ///< what the file gives (blocks may be missing)
  std::optional<Geodetic> origin;  ///< world frame origin; none: the first valid fix
  FusionTuning fusion;
  bool slam_enabled = true;
  std::size_t slam_queue_frames = 8;
  SlamFeedbackConfig slam_feedback;
};

/// The top-level sections read_pipeline_config reads.
const std::vector<std::string>& pipeline_sections();

/// Reads the pipeline's sections (of `doc`, split by YamlDoc::sections; absent ones keep
/// their defaults). Throws InputError("FILE:LINE: KEY: ...") on a bad key or value, and
/// when a Kalibr file it names cannot be read or is malformed (naming that file and
/// line). Relative Kalibr file paths are resolved against doc.file()'s directory.
PipelineConfig read_pipeline_config(const YamlDoc& doc, const YamlSections& sections);

/// Calibration for a replay: `session`'s blocks win; a block the session lacks comes
/// from `config`; within a block both have, an optional value the session leaves out
/// (mag0.declination_deg, cam0.rate_hz, imu0.update_rate = 0) comes from `config`.
SessionCalibration merge_calibration(const SessionCalibration& session,
                                     const SessionCalibration& config);

}  // namespace geoposed::pipeline
