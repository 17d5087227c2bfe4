// Conversion of core types to geoposed.v1 messages.

#include <gtest/gtest.h>

#include "geoposed/proto/convert.hpp"

namespace geoposed::proto {
namespace {

TEST(Convert, PoseCarriesEnuAndExactWgs84) {
  const EnuFrame world(Geodetic{48.0, 11.0, 500.0});
  PoseEstimate e;
  e.t_ns = 123456789;
  e.p_WX = Eigen::Vector3d(1000.0, 2000.0, 10.0);
  e.q_WX = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
  Eigen::Matrix<double, 6, 6> P = Eigen::Matrix<double, 6, 6>::Identity();
  P(0, 1) = 0.25;
  e.covariance = P;
  e.v_WX = Eigen::Vector3d(1, 2, 3);
  e.initialised = true;
  const v1::Pose m = to_message(e, world, std::int64_t{1'000}, GnssQuality::kRtkFixed);
  EXPECT_EQ(m.t_ns(), 123456789);
  EXPECT_EQ(m.utc_unix_ns(), 123457789);
  const Geodetic g = world.to_geodetic(e.p_WX);
  EXPECT_DOUBLE_EQ(m.position().latitude_deg(), g.latitude_deg);
  EXPECT_DOUBLE_EQ(m.position().longitude_deg(), g.longitude_deg);
  EXPECT_GT(m.position().longitude_deg(), 11.0);  // east of the origin
  EXPECT_GT(m.position().latitude_deg(), 48.0);   // north of the origin
  EXPECT_EQ(m.p_w().x(), 1000.0);
  EXPECT_NEAR(m.q_w_frame().w(), std::cos(0.15), 1e-15);
  EXPECT_NEAR(m.q_w_frame().z(), std::sin(0.15), 1e-15);
  ASSERT_EQ(m.covariance_size(), 36);
  EXPECT_EQ(m.covariance(1), 0.25);  // row-major (0,1)
  EXPECT_EQ(m.gnss_quality(), v1::GNSS_QUALITY_RTK_FIXED);
  const PoseEstimate back = from_message(m);
  EXPECT_EQ(back.p_WX, e.p_WX);
  EXPECT_TRUE(back.q_WX.isApprox(e.q_WX));
  EXPECT_EQ(*back.covariance, P);
  EXPECT_EQ(*back.v_WX, *e.v_WX);
}

TEST(Convert, PoseWithoutCovarianceOrUtcLeavesThemOut) {
  const EnuFrame world(Geodetic{0, 0, 0});
  const v1::Pose m = to_message(PoseEstimate{}, world);
  EXPECT_FALSE(m.has_utc_unix_ns());
  EXPECT_EQ(m.covariance_size(), 0);
  EXPECT_FALSE(m.has_v_w());
}

TEST(Convert, SlamCameraPoseKeepsItsSource) {
  const EnuFrame world(Geodetic{48.0, 11.0, 500.0});
  PoseEstimate e;
  e.frame = PoseFrame::kCamera;
  e.source = PoseSource::kSlam;
  const v1::Pose m = to_message(e, world);
  EXPECT_EQ(m.source(), v1::SOURCE_SLAM);
  EXPECT_EQ(m.frame(), v1::FRAME_CAMERA);
  const PoseEstimate back = from_message(m);
  EXPECT_EQ(back.source, PoseSource::kSlam);
  EXPECT_EQ(back.frame, PoseFrame::kCamera);
}

TEST(Convert, GnssFixRoundTripsOptionalFields) {
  GnssFix f;
  f.t_ns = 5;
  f.mode = GnssFixMode::k3D;
  f.quality = GnssQuality::kDgps;
  f.position = {1, 2, 3};
  f.hdop = 0.9;
  f.satellites_used = 11;
  const v1::GnssFix m = to_message(f);
  EXPECT_EQ(m.mode(), 3u);
  EXPECT_FALSE(m.has_vdop());
  const GnssFix back = from_message(m);
  EXPECT_EQ(*back.hdop, 0.9);
  EXPECT_FALSE(back.vdop);
  EXPECT_EQ(*back.satellites_used, 11);
  EXPECT_EQ(back.quality, GnssQuality::kDgps);
}

TEST(Convert, CameraCalibrationExtrinsics) {
  CameraCalibration c;
  c.fu = 450;
  c.distortion_model = DistortionModel::kRadTan;
  c.distortion_coeffs = {0.1, 0.2, 0.3, 0.4};
  c.T_cam_imu.translation() = Eigen::Vector3d(0.1, 0, 0);
  const v1::CameraCalibration m = to_message(c);
  EXPECT_EQ(m.distortion_model(), "radtan");
  EXPECT_EQ(m.distortion_coeffs_size(), 4);
  EXPECT_EQ(m.p_c_b().x(), 0.1);
  EXPECT_EQ(m.q_c_b().w(), 1.0);
}

}  // namespace
}  // namespace geoposed::proto

#include "geoposed/proto/geopose.hpp"

namespace geoposed::proto {
namespace {

TEST(GeoPose, AtTheOriginItIsTheWorldOrientation) {
  const Geodetic origin{48.0, 11.0, 500.0};
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  const auto g = to_geopose(origin, origin, q);
  EXPECT_TRUE(g.q_L_X.isApprox(q, 1e-12));
}

TEST(GeoPose, FarFromTheOriginTheLocalVerticalIsUsed) {
  // An object 100 km east of the origin whose z axis points along the local vertical
  // there: in W that vertical is tilted towards east-up by ~0.9 degrees.
  const Geodetic origin{0.0, 0.0, 0.0};
  const Geodetic at{0.0, 0.9, 0.0};
  const EnuFrame W(origin);
  const EnuFrame L(at);
  const Eigen::Vector3d up_L_in_W = W.R_ECEF_W().transpose() * L.R_ECEF_W().col(2);
  EXPECT_GT(up_L_in_W.x(), 0.01);  // tilted east
  const Eigen::Quaterniond q_W_X =
      Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), up_L_in_W);
  const auto g = to_geopose(origin, at, q_W_X);
  const Eigen::Vector3d z_X_in_L = g.q_L_X * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(z_X_in_L.z(), 1.0, 1e-12);
}

}  // namespace
}  // namespace geoposed::proto
