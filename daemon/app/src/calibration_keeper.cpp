#include "geoposed/app/calibration_keeper.hpp"

#include <spdlog/spdlog.h>

#include <cmath>
#include <numbers>

#include "geoposed/core/error.hpp"

namespace geoposed::app {

CalibrationKeeper::CalibrationKeeper(CalibrationKeeperOptions options)
    : options_(std::move(options)) {
  if (!options_.directory) return;
  store_.emplace(*options_.directory);
  try {
    loaded_ = store_->load(options_.device);
    if (loaded_) {
      const auto& c = loaded_->calibration;
      spdlog::info(
          "magnetometer calibration loaded from {}: hard iron [{:.2f} {:.2f} {:.2f}] uT, {} "
          "observable axes",
          store_->file().string(), c.hard_iron_uT.x(), c.hard_iron_uT.y(), c.hard_iron_uT.z(),
          c.observable_axes);
    } else {
      spdlog::info("no stored magnetometer calibration ({} does not exist yet)",
                   store_->file().string());
    }
  } catch (const std::exception& e) {  // InputError names the file; any other: say which
    load_error_ = dynamic_cast<const InputError*>(&e) ? std::string(e.what())
                                                      : store_->file().string() + ": " + e.what();
    spdlog::error("stored magnetometer calibration ignored: {}", load_error_);
    loaded_.reset();
  }
}

std::optional<std::filesystem::path> CalibrationKeeper::file() const {
  if (!store_) return std::nullopt;
  return store_->file();
}

void CalibrationKeeper::seed(fusion::EstimatorConfig& config) const {
  if (loaded_ && config.mag.calibrate) config.mag.stored_calibration = loaded_->calibration;
}

bool CalibrationKeeper::worth_saving(const fusion::MagCalibration& c) const {
  if (!store_ || !c.converged || c.samples <= 0) return false;  // nothing learned this run
  if (!saved_) return true;
  return c.samples != saved_->samples || c.hard_iron_uT != saved_->hard_iron_uT ||
         c.hard_iron_cov != saved_->hard_iron_cov;
}

bool CalibrationKeeper::save(const fusion::MagCalibration& c, std::int64_t unix_now_ns) {
  StoredMagCalibration s{c, options_.device, unix_now_ns};
  try {
    store_->save(s);
  } catch (const std::exception& e) {
    spdlog::error("magnetometer calibration not saved: {}", e.what());
    return false;
  }
  const bool first = !saved_;
  saved_ = c;
  saved_unix_ns_ = unix_now_ns;
  spdlog::log(first ? spdlog::level::info : spdlog::level::debug,
              "magnetometer calibration saved to {} ({} samples, {} observable axes)",
              store_->file().string(), c.samples, c.observable_axes);
  return true;
}

bool CalibrationKeeper::observe(const std::optional<fusion::MagCalibration>& current,
                                Clock::time_point now, std::int64_t unix_now_ns) {
  if (!current || !worth_saving(*current)) return false;
  const auto period = std::chrono::duration<double>(options_.save_period_s);
  if (last_attempt_ && now - *last_attempt_ < period) return false;
  last_attempt_ = now;
  return save(*current, unix_now_ns);
}

bool CalibrationKeeper::flush(const std::optional<fusion::MagCalibration>& current,
                              std::int64_t unix_now_ns) {
  if (!current || !worth_saving(*current)) return false;
  return save(*current, unix_now_ns);
}

service::MagCalibrationReport CalibrationKeeper::describe(const fusion::MagCalibration& c) {
  service::MagCalibrationReport r;
  r.converged = c.converged;
  for (int i = 0; i < 3; ++i) {
    r.hard_iron_uT[i] = c.hard_iron_uT(i);
    r.hard_iron_sigma_uT[i] = std::sqrt(std::max(c.hard_iron_cov(i, i), 0.0));
  }
  r.observable_axes = c.observable_axes;
  r.field_determined = c.field_determined;
  r.field_norm_uT = c.field_norm_uT;
  r.field_inclination_deg = c.field_inclination_rad * 180.0 / std::numbers::pi;
  r.residual_rms_uT = c.residual_rms_uT;
  r.samples = c.samples;
  r.source = "learned";
  return r;
}

service::MagCalibrationReport CalibrationKeeper::report(const fusion::MagCalibration& c) const {
  service::MagCalibrationReport r = describe(c);
  const bool as_loaded = loaded_ && c.samples == 0 && c.converged &&
                         c.hard_iron_uT == loaded_->calibration.hard_iron_uT;
  r.source = as_loaded ? "stored" : "learned";
  if (store_) r.file = store_->file().string();
  if (loaded_) r.loaded_saved_unix_ns = loaded_->saved_unix_ns;
  r.saved_unix_ns = saved_unix_ns_;
  r.load_error = load_error_;
  return r;
}

}  // namespace geoposed::app
