// EstimatorConfig::from_calibration: the sensor models a session's calibration gives the
// filter. Here the IMU biases' priors: the device's declared spread when it declares one
// (session.yaml / configuration imu0.gyroscope_bias_sigma, accelerometer_bias_sigma),
// else a raw part's (InitialSigmas' defaults), and that prior is the initial covariance
// the filter starts with.
#include <gtest/gtest.h>

#include <cmath>

#include "geoposed/fusion/estimator.hpp"
#include "synthetic.hpp"

namespace geoposed::fusion {
namespace {

const EnuFrame kWorld(Geodetic{47.070714, 15.438129, 353.0});

SessionCalibration with_imu(std::optional<double> gyro_sigma, std::optional<double> accel_sigma) {
  SessionCalibration c;
  c.imu0 = ImuNoiseModel{200, 1.7e-4, 2e-5, 2e-3, 3e-4, gyro_sigma, accel_sigma};
  return c;
}

TEST(EstimatorConfig, TheBiasPriorsAreTheDeclaredSpreadElseARawPartsWiderOne) {
  const EstimatorConfig declared =
      EstimatorConfig::from_calibration(with_imu(0.003, 0.02), kWorld);
  EXPECT_EQ(declared.init.sigmas.gyro_bias, 0.003);
  EXPECT_EQ(declared.init.sigmas.accel_bias, 0.02);

  const EstimatorConfig raw = EstimatorConfig::from_calibration(with_imu({}, {}), kWorld);
  EXPECT_EQ(raw.init.sigmas.gyro_bias, InitialSigmas{}.gyro_bias);
  EXPECT_EQ(raw.init.sigmas.accel_bias, InitialSigmas{}.accel_bias);
  // A raw part's spread (issue 11's population: per-axis biases up to 0.02 rad/s and
  // 0.15 m/s^2, uniform) is wider than what the simulator's calibrated sensor declares.
  EXPECT_NEAR(raw.init.sigmas.gyro_bias, 0.02 / std::sqrt(3.0), 1e-4);
  EXPECT_NEAR(raw.init.sigmas.accel_bias, 0.15 / std::sqrt(3.0), 1e-3);
  EXPECT_GT(raw.init.sigmas.gyro_bias, 0.005);
  EXPECT_GT(raw.init.sigmas.accel_bias, 0.05);

  // One declared, the other not: each on its own.
  const EstimatorConfig half = EstimatorConfig::from_calibration(with_imu(0.001, {}), kWorld);
  EXPECT_EQ(half.init.sigmas.gyro_bias, 0.001);
  EXPECT_EQ(half.init.sigmas.accel_bias, InitialSigmas{}.accel_bias);
}

// The prior is what the running filter starts from: the bias blocks of its first state's
// covariance (a static start: the initialiser's, before any update) are sigma^2 I.
TEST(EstimatorConfig, TheDeclaredBiasSpreadIsTheFiltersInitialCovariance) {
  testing::Trajectory still;
  still.stationary = true;
  testing::SensorSetup s;
  const auto sc = testing::make_scenario(still, s, 5.0, 3);
  for (const double sigma_g : {0.001, 0.02}) {
    EstimatorConfig cfg = testing::config_for(s);
    const EstimatorConfig from =
        EstimatorConfig::from_calibration(with_imu(sigma_g, 4.0 * sigma_g), kWorld);
    cfg.init.sigmas = from.init.sigmas;
    Estimator est(cfg);
    std::optional<ErrorCovariance> P0;
    testing::feed(
        est, sc, [](std::size_t) { return DurationNs{80'000'000}; },
        [&](std::size_t) {
          if (est.running() && !P0) P0 = est.state().P;
        });
    ASSERT_TRUE(P0) << "never started";
    const Eigen::Matrix3d Pg = P0->block<3, 3>(ErrorIndex::kBg, ErrorIndex::kBg);
    const Eigen::Matrix3d Pa = P0->block<3, 3>(ErrorIndex::kBa, ErrorIndex::kBa);
    EXPECT_TRUE(Pg.isApprox(Eigen::Matrix3d::Identity() * sigma_g * sigma_g, 1e-12)) << Pg;
    EXPECT_TRUE(Pa.isApprox(Eigen::Matrix3d::Identity() * 16.0 * sigma_g * sigma_g, 1e-12)) << Pa;
  }
}

}  // namespace
}  // namespace geoposed::fusion
