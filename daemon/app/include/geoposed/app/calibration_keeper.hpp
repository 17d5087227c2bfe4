#pragma once
// CalibrationKeeper: the service's side of the magnetometer calibration's life across
// restarts (issue 11). At start it loads the stored calibration (CalibrationStore) to seed
// the estimator with; while the service runs it saves what the estimator has learned
// (converged, on samples of this run) at most every save_period_s; at stop it saves what
// is still unsaved; and it describes the calibration for the status (converged, hard iron
// and sigma, observable axes, "stored" from FILE or "learned").
//
// A plain object with no thread and no clock of its own: the caller passes the times. A
// corrupt or foreign file is logged with its error (naming the file) and ignored; a
// failed save is logged and retried at the next period. Never throws for bad files.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "geoposed/app/calibration_store.hpp"
#include "geoposed/fusion/estimator_config.hpp"
#include "geoposed/fusion/mag_calibration.hpp"
#include "geoposed/service/publisher.hpp"

namespace geoposed::app {

struct CalibrationKeeperOptions {
  std::optional<std::filesystem::path> directory;  ///< state_directory(); none: not kept
  std::string device;                              ///< mag_device_id() of the magnetometer
  double save_period_s = 60.0;                     ///< at most one save per period
};

class CalibrationKeeper {
 public:
  using Clock = std::chrono::steady_clock;

  /// Loads the stored calibration, if any (logged: loaded, none, or the error and ignored).
  explicit CalibrationKeeper(CalibrationKeeperOptions options);

  /// The calibration loaded at start (what the estimator is seeded with).
  const std::optional<StoredMagCalibration>& loaded() const { return loaded_; }
  /// The error that made the stored file unusable ("FILE: field: what"); empty if none.
  const std::string& load_error() const { return load_error_; }
  /// The file calibrations are kept in; none without a state directory.
  std::optional<std::filesystem::path> file() const;

  /// Seeds the estimator: mag.stored_calibration = the loaded one, when the estimator
  /// calibrates online (`fusion: {magnetometer: {calibrate: true}}`). A loaded
  /// calibration is otherwise not applied (the samples are taken as calibrated).
  void seed(fusion::EstimatorConfig& config) const;

  /// The estimator's calibration now (none while there is no estimator): saves it when
  /// it is worth keeping (converged, learned on samples of this run, different from what
  /// was saved) and the last save is at least save_period_s before `now`. Returns true
  /// when it saved.
  bool observe(const std::optional<fusion::MagCalibration>& current, Clock::time_point now,
               std::int64_t unix_now_ns);
  /// At stop: saves what is worth keeping and not saved yet, whatever the period.
  bool flush(const std::optional<fusion::MagCalibration>& current, std::int64_t unix_now_ns);

  /// The status part of `current` (the estimator's calibration): describe() plus where
  /// it came from and where it is kept.
  service::MagCalibrationReport report(const fusion::MagCalibration& current) const;
  /// The calibration's own figures (source "learned", no file): replay's status.
  static service::MagCalibrationReport describe(const fusion::MagCalibration& current);

 private:
  bool worth_saving(const fusion::MagCalibration& c) const;
  bool save(const fusion::MagCalibration& c, std::int64_t unix_now_ns);

  CalibrationKeeperOptions options_;
  std::optional<CalibrationStore> store_;
  std::optional<StoredMagCalibration> loaded_;
  std::string load_error_;
  std::optional<fusion::MagCalibration> saved_;  ///< the last one saved in this run
  std::optional<std::int64_t> saved_unix_ns_;
  std::optional<Clock::time_point> last_attempt_;
};

}  // namespace geoposed::app
