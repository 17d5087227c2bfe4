#pragma once
// CalibrationStore: the magnetometer calibration kept across restarts of the service
// (issue 11), one versioned JSON file in the service's state directory.
//
// The file (`DIR/mag-calibration.json`) holds the converged result of the estimator's
// online hard-iron fit (fusion::MagCalibration) with the device it belongs to and when it
// was saved:
//
//   {"format": "geoposed.mag_calibration", "version": 1, "device": "mag0 iio:device1",
//    "saved_unix_ns": ..., "hard_iron_uT": [x, y, z], "hard_iron_cov_uT2": [9 values,
//    row-major], "field_norm_uT": ..., "field_inclination_rad": ..., "residual_rms_uT": ...,
//    "samples": ..., "observable_axes": ..., "field_determined": ..., "converged": true}
//
// save() writes a temporary file in the same directory, fsyncs it and renames it over
// the old one (atomic: a reader, or a restart after a crash, sees the old file or the
// new one, never half of one). load() refuses anything it cannot vouch for with an
// InputError naming the file and the field: not JSON, another format or version, a
// missing or non-finite value, a covariance that is not symmetric positive definite, a
// calibration that had not converged, or one saved for another device ("foreign"). The
// service logs that and starts without it; nothing here crashes on garbage.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "geoposed/fusion/mag_calibration.hpp"

namespace geoposed::app {

/// A stored calibration: the value, the device it was learned on, when it was saved.
struct StoredMagCalibration {
  fusion::MagCalibration calibration;
  std::string device;              ///< which magnetometer (mag_device_id)
  std::int64_t saved_unix_ns = 0;  ///< wall clock at save()
};

/// The JSON text of `stored` (the file's content).
std::string to_json(const StoredMagCalibration& stored);
/// Parses the file's content; `file` names it in errors. Throws InputError.
StoredMagCalibration parse_stored_mag_calibration(const std::string& text,
                                                  const std::filesystem::path& file);

class CalibrationStore {
 public:
  static constexpr int kVersion = 1;
  static constexpr const char* kFormat = "geoposed.mag_calibration";
  static constexpr const char* kFileName = "mag-calibration.json";

  explicit CalibrationStore(std::filesystem::path directory);

  const std::filesystem::path& file() const { return file_; }

  /// The stored calibration for `device`; nullopt when there is no file. Throws
  /// InputError (naming the file) when it is corrupt, of another format or version, not
  /// converged, or for another device.
  std::optional<StoredMagCalibration> load(const std::string& device) const;
  /// Writes atomically (temporary file, fsync, rename, fsync of the directory); creates
  /// the directory if missing. Throws std::runtime_error naming the file on failure.
  void save(const StoredMagCalibration& stored) const;

 private:
  std::filesystem::path directory_, file_;
};

/// The state directory: the first entry of `$STATE_DIRECTORY` (systemd's
/// StateDirectory=, colon-separated) when set and not empty, else `configured`
/// (service.state_directory) when not empty, else none (nothing is kept).
std::optional<std::filesystem::path> state_directory(const char* state_directory_env,
                                                     const std::string& configured);

/// Names the magnetometer a calibration belongs to, from the device configuration:
/// "LABEL DEVICE", e.g. "mag0 iio:device1", "mag0 name=ak8975", "imu0 sysfs=/sys/...".
std::string mag_device_id(const std::string& label, const std::string& device,
                          const std::string& name, const std::filesystem::path& sysfs);

}  // namespace geoposed::app
