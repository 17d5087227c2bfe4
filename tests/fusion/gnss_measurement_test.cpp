#include "geoposed/fusion/gnss_measurement.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace geoposed::fusion {
namespace {

GnssFix good_fix(const EnuFrame& world, const Eigen::Vector3d& p_W) {
  GnssFix f;
  f.t_ns = 123;
  f.mode = GnssFixMode::k3D;
  f.quality = GnssQuality::kGps;
  f.position = world.to_geodetic(p_W);
  f.cov_enu = Eigen::Vector3d(4.0, 9.0, 16.0).asDiagonal();
  f.hdop = 1.0;
  f.satellites_used = 10;
  return f;
}

/// The reported covariance as it is (the default scales it: GnssTuning::sigma_scale).
GnssTuning as_reported() {
  GnssTuning t;
  t.sigma_scale = 1.0;
  return t;
}

TEST(GnssMeasurement, ConvertsPositionAndCovarianceIntoW) {
  const EnuFrame world(Geodetic{47.07, 15.44, 350.0});
  const GnssFix f = good_fix(world, Eigen::Vector3d(30.0, -20.0, 5.0));
  const GnssConversion c = convert_gnss_fix(f, world, as_reported());
  ASSERT_TRUE(c.measurement);
  EXPECT_LT((c.measurement->position.p_WA - Eigen::Vector3d(30.0, -20.0, 5.0)).norm(), 1e-6);
  EXPECT_EQ(c.measurement->t_ns, 123);
  EXPECT_FALSE(c.measurement->position.horizontal_only);
  // Near the origin, ENU at the fix ~ W.
  EXPECT_NEAR(c.measurement->position.cov_W(1, 1), 9.0, 1e-4);
  // sigma_scale multiplies every sigma (the default does not trust a consumer receiver).
  GnssTuning t = as_reported();
  t.sigma_scale = 1.5;
  const Eigen::Matrix3d scaled = convert_gnss_fix(f, world, t).measurement->position.cov_W;
  EXPECT_LT((scaled - 2.25 * c.measurement->position.cov_W).norm(), 1e-9);
  EXPECT_GT(GnssTuning{}.sigma_scale, 1.0);
}

TEST(GnssMeasurement, RotatesFarAwayFixesIntoW) {
  // 50 km east: ENU at the fix differs from W by ~0.45 deg about the local north axis.
  // The covariance and the velocity (due north at the fix) come into W by R_W_L.
  const EnuFrame world(Geodetic{47.0, 15.0, 0.0});
  const Geodetic far{47.0, 15.0 + 50.0 / (111.32 * std::cos(47.0 * std::numbers::pi / 180)), 0.0};
  GnssFix f = good_fix(world, world.to_enu(far));
  f.speed_mps = 2.0;
  f.track_deg = 0.0;
  f.climb_mps = 0.0;
  const GnssConversion c = convert_gnss_fix(f, world, as_reported());
  ASSERT_TRUE(c.measurement && c.measurement->velocity);
  const Eigen::Matrix3d R = world.R_W_L(f.position);
  EXPECT_GT(R.col(2).x(), 0.005);  // the fix's up axis tilts towards +East in W
  const Eigen::Matrix3d cov_F = Eigen::Vector3d(4.0, 9.0, 16.0).asDiagonal();
  EXPECT_LT((c.measurement->position.cov_W - R * cov_F * R.transpose()).norm(), 1e-9);
  EXPECT_LT((c.measurement->velocity->v_WA - 2.0 * R.col(1)).norm(), 1e-12);
  EXPECT_GT(c.measurement->position.cov_W(0, 2), 0.01);  // up and east mix in W
}

TEST(GnssMeasurement, RejectsAndInflatesByQuality) {
  const EnuFrame world(Geodetic{47.0, 15.0, 0.0});
  GnssTuning t = as_reported();
  GnssFix f = good_fix(world, Eigen::Vector3d::Zero());
  f.quality = GnssQuality::kEstimated;
  EXPECT_EQ(convert_gnss_fix(f, world, t).reason, GnssRejectReason::kQuality);
  f.quality = GnssQuality::kInvalid;
  EXPECT_EQ(convert_gnss_fix(f, world, t).reason, GnssRejectReason::kQuality);
  f = good_fix(world, Eigen::Vector3d::Zero());
  f.mode = GnssFixMode::kNoFix;
  EXPECT_EQ(convert_gnss_fix(f, world, t).reason, GnssRejectReason::kNoFix);
  f = good_fix(world, Eigen::Vector3d::Zero());
  f.satellites_used = 3;
  EXPECT_EQ(convert_gnss_fix(f, world, t).reason, GnssRejectReason::kSatellites);
  f = good_fix(world, Eigen::Vector3d::Zero());
  f.hdop = 12.0;
  EXPECT_EQ(convert_gnss_fix(f, world, t).reason, GnssRejectReason::kHdop);
  f.hdop = 6.0;  // inflated by (6/3)^2
  const auto c = convert_gnss_fix(f, world, t);
  ASSERT_TRUE(c.measurement);
  EXPECT_NEAR(c.measurement->position.cov_W(2, 2), 16.0 * 4.0, 1e-3);
  f = good_fix(world, Eigen::Vector3d::Zero());
  f.position.latitude_deg = std::nan("");
  EXPECT_EQ(convert_gnss_fix(f, world, t).reason, GnssRejectReason::kNonFinite);
  // Quality scaling from the table (RTK float inflated here by configuration).
  t.quality_variance_scale[static_cast<int>(GnssQuality::kRtkFloat)] = 10.0;
  f = good_fix(world, Eigen::Vector3d::Zero());
  f.quality = GnssQuality::kRtkFloat;
  EXPECT_NEAR(convert_gnss_fix(f, world, t).measurement->position.cov_W(2, 2), 160.0, 1e-2);
}

TEST(GnssMeasurement, DopFallbackAnd2DAndVelocity) {
  const EnuFrame world(Geodetic{47.0, 15.0, 0.0});
  GnssFix f = good_fix(world, Eigen::Vector3d::Zero());
  f.cov_enu.reset();
  f.hdop = 1.5;
  f.vdop = 2.0;
  f.mode = GnssFixMode::k2D;
  f.speed_mps = 2.0;
  f.track_deg = 90.0;  // due east
  f.magnetic_variation_deg = 4.5;
  GnssTuning t = as_reported();
  const auto m = convert_gnss_fix(f, world, t).measurement;
  ASSERT_TRUE(m);
  EXPECT_TRUE(m->position.horizontal_only);
  EXPECT_NEAR(m->position.cov_W(0, 0), 1.5 * 4.0 * 1.5 * 4.0 / 2.0, 1e-6);
  EXPECT_NEAR(m->position.cov_W(2, 2), 8.0 * 8.0, 1e-6);
  ASSERT_TRUE(m->velocity);
  EXPECT_TRUE(m->velocity->horizontal_only);
  EXPECT_LT((m->velocity->v_WA - Eigen::Vector3d(2.0, 0.0, 0.0)).norm(), 1e-9);
  EXPECT_NEAR(*m->magnetic_variation_rad, 4.5 * std::numbers::pi / 180.0, 1e-12);
  // Without VDOP: vertical = vdop_per_hdop (1.6) x HDOP x UERE, 2.3x the per-axis
  // horizontal sigma, not 1:1.
  f.vdop.reset();
  const auto m2 = convert_gnss_fix(f, world, t).measurement;
  ASSERT_TRUE(m2);
  EXPECT_NEAR(m2->position.cov_W(2, 2), std::pow(1.6 * 1.5 * 4.0, 2), 1e-6);
  EXPECT_NEAR(std::sqrt(m2->position.cov_W(2, 2) / m2->position.cov_W(0, 0)),
              1.6 * std::sqrt(2.0), 1e-6);
}

}  // namespace
}  // namespace geoposed::fusion
