#include "geoposed/fusion/estimator_config.hpp"

#include <numbers>

namespace geoposed::fusion {

EstimatorConfig EstimatorConfig::from_calibration(const SessionCalibration& calibration,
                                                  const EnuFrame& world) {
  EstimatorConfig c;
  c.world = world;
  if (calibration.imu0) {
    c.imu_noise = ImuNoiseDensities::from(*calibration.imu0);
    if (calibration.imu0->update_rate_hz > 0.0) c.imu_rate_hz = calibration.imu0->update_rate_hz;
    if (calibration.imu0->gyroscope_bias_sigma)
      c.init.sigmas.gyro_bias = *calibration.imu0->gyroscope_bias_sigma;
    if (calibration.imu0->accelerometer_bias_sigma)
      c.init.sigmas.accel_bias = *calibration.imu0->accelerometer_bias_sigma;
  }
  if (calibration.gnss0) c.p_BA = calibration.gnss0->p_imu_antenna;
  if (calibration.mag0 && calibration.mag0->declination_deg) {
    c.declination_rad = *calibration.mag0->declination_deg * std::numbers::pi / 180.0;
  }
  if (calibration.mag0) c.mag.hard_iron_sigma_uT = calibration.mag0->hard_iron_sigma_uT;
  return c;
}

}  // namespace geoposed::fusion
