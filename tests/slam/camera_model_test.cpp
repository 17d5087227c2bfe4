// CameraModel: pixels <-> bearings for radtan (EuRoC), equidistant and none; bad
// calibrations are refused naming the field.
#include "geoposed/slam/camera_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <stdexcept>
#include <string>

namespace geoposed::slam {
namespace {

CameraCalibration euroc_radtan() {
  CameraCalibration c;  // EuRoC cam0 (mav0/cam0/sensor.yaml)
  c.fu = 458.654;
  c.fv = 457.296;
  c.pu = 367.215;
  c.pv = 248.375;
  c.distortion_model = DistortionModel::kRadTan;
  c.distortion_coeffs = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
  c.width = 752;
  c.height = 480;
  return c;
}

CameraCalibration equidistant() {
  CameraCalibration c;  // a 640x480 equidistant lens, all of it within 90 deg of the axis
  c.fu = 300.2;
  c.fv = 299.8;
  c.pu = 321.4;
  c.pv = 238.9;
  c.distortion_model = DistortionModel::kEquidistant;
  c.distortion_coeffs = {-0.01, 0.002, -0.0005, 0.0001};
  c.width = 640;
  c.height = 480;
  return c;
}

CameraCalibration tum_vi_fisheye() {
  CameraCalibration c;  // TUM-VI cam0 (512x512, Kalibr pinhole-equi)
  c.fu = 190.978;
  c.fv = 190.973;
  c.pu = 254.932;
  c.pv = 256.897;
  c.distortion_model = DistortionModel::kEquidistant;
  c.distortion_coeffs = {0.00348238, 0.000715035, -0.00205323, 0.000202937};
  c.width = 512;
  c.height = 512;
  return c;
}

CameraCalibration pinhole() {
  CameraCalibration c;  // rectified (KITTI-like 1241x376)
  c.fu = c.fv = 718.856;
  c.pu = 607.1928;
  c.pv = 185.2157;
  c.width = 1241;
  c.height = 376;
  return c;
}

/// The equidistant image radius [px, in units of fu] of a ray at angle theta.
double equidistant_radius(const std::vector<double>& k, double theta) {
  const double t2 = theta * theta;
  return theta * (1 + k[0] * t2 + k[1] * t2 * t2 + k[2] * t2 * t2 * t2 + k[3] * t2 * t2 * t2 * t2);
}

/// The worst |project(bearing(px)) - px| over a grid of pixels covering the whole image.
/// Pixels whose bearing looks backwards (z <= 0: a fisheye's corners) cannot be projected;
/// they are counted in `behind` and checked against the equidistant formula instead.
double worst_round_trip_px(const CameraModel& camera, int* behind = nullptr) {
  double worst = 0;
  int checked = 0, backwards = 0;
  const auto& c = camera.calibration();
  for (int j = 0; j <= 24; ++j)
    for (int i = 0; i <= 32; ++i) {
      const double u = i * (camera.width() - 1) / 32.0, v = j * (camera.height() - 1) / 24.0;
      const Eigen::Vector2d px(u, v);
      const Eigen::Vector3d f = camera.bearing(px);
      EXPECT_NEAR(f.norm(), 1.0, 1e-12);
      ++checked;
      if (f.z() <= 0 && behind) {
        ++backwards;
        const double theta = std::atan2(f.head<2>().norm(), f.z());
        const double r = std::hypot((u - c.pu) / c.fu, (v - c.pv) / c.fv);
        EXPECT_NEAR(equidistant_radius(c.distortion_coeffs, theta), r, 1e-9);
        EXPECT_NEAR(std::atan2(f.y(), f.x()), std::atan2((v - c.pv) / c.fv, (u - c.pu) / c.fu),
                    1e-9);
        continue;
      }
      const auto back = camera.project(f * 3.7, -0.01);  // any depth; the border pixels too
      if (!back) {
        ADD_FAILURE() << "pixel " << u << "," << v << " does not project back";
        continue;
      }
      worst = std::max(worst, (*back - px).norm());
    }
  EXPECT_EQ(checked, 25 * 33);
  if (behind) *behind = backwards;
  return worst;
}

TEST(CameraModel, RoundTripOverTheImageForAllThreeModels) {
  EXPECT_LT(worst_round_trip_px(CameraModel(euroc_radtan())), 1e-3);
  EXPECT_LT(worst_round_trip_px(CameraModel(equidistant())), 1e-3);
  EXPECT_LT(worst_round_trip_px(CameraModel(pinhole())), 1e-6);
}

TEST(CameraModel, FisheyeCornersBeyondNinetyDegrees) {
  // TUM-VI's 512x512 fisheye (fu 190 px): its corners see rays more than 90 degrees off
  // the axis. Their bearings point backwards (checked against the formula); the rest
  // round-trip.
  int behind = 0;
  EXPECT_LT(worst_round_trip_px(CameraModel(tum_vi_fisheye()), &behind), 1e-3);
  EXPECT_GT(behind, 0);
}

TEST(CameraModel, BatchBearingsEqualSingleOnes) {
  const CameraModel camera(euroc_radtan());
  const std::vector<Eigen::Vector2d> px = {{0, 0}, {751, 479}, {367.2, 248.4}, {100.5, 400.25}};
  const auto many = camera.bearings(px);
  ASSERT_EQ(many.size(), px.size());
  for (std::size_t i = 0; i < px.size(); ++i) EXPECT_EQ(many[i], camera.bearing(px[i]));
  EXPECT_TRUE(camera.bearings({}).empty());
}

TEST(CameraModel, ProjectionAgreesWithOpenCv) {
  // project() is a closed form; OpenCV's projectPoints / fisheye::projectPoints are the
  // reference for the radtan and equidistant models.
  std::vector<cv::Point3d> points;
  for (double x = -0.6; x <= 0.6; x += 0.15)
    for (double y = -0.4; y <= 0.4; y += 0.1) points.emplace_back(x, y, 1.0);
  for (const auto& calibration : {euroc_radtan(), equidistant(), tum_vi_fisheye()}) {
    const CameraModel camera(calibration);
    const cv::Matx33d K(calibration.fu, 0, calibration.pu, 0, calibration.fv, calibration.pv, 0, 0,
                        1);
    std::vector<cv::Point2d> expected;
    if (calibration.distortion_model == DistortionModel::kRadTan)
      cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K,
                        calibration.distortion_coeffs, expected);
    else
      cv::fisheye::projectPoints(points, expected, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K,
                                 calibration.distortion_coeffs);
    for (std::size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector3d p(points[i].x, points[i].y, points[i].z);
      const Eigen::Vector2d want(expected[i].x, expected[i].y);
      const auto got = camera.project(p, -1e6);  // no image bound: compare the formula
      ASSERT_TRUE(got) << to_string(calibration.distortion_model) << " point " << i;
      EXPECT_LT((*got - want).norm(), 1e-9) << to_string(calibration.distortion_model);
    }
  }
}

TEST(CameraModel, ProjectRefusesPointsBehindOrOutside) {
  const CameraModel camera(euroc_radtan());
  EXPECT_FALSE(camera.project({0, 0, -1}));
  EXPECT_FALSE(camera.project({0, 0, 0}));
  EXPECT_FALSE(camera.project({5, 0, 1}));  // far outside the view
  EXPECT_FALSE(camera.project({std::nan(""), 0, 1}));
  const auto centre = camera.project({0, 0, 2});
  ASSERT_TRUE(centre);
  EXPECT_NEAR(centre->x(), 367.215, 1e-12);
  EXPECT_NEAR(centre->y(), 248.375, 1e-12);
  // The margin: the corner pixel is inside with 0 and outside with 2 px.
  const Eigen::Vector3d corner = camera.bearing({1, 1});
  EXPECT_TRUE(camera.project(corner, 0));
  EXPECT_FALSE(camera.project(corner, 2));
  EXPECT_TRUE(camera.in_image({0, 0}));
  EXPECT_TRUE(camera.in_image({751, 479}));
  EXPECT_FALSE(camera.in_image({751.5, 10}));
  EXPECT_FALSE(camera.in_image({-0.1, 10}));
}

TEST(CameraModel, AFoldingLensIsCutOffWhereItFolds) {
  // A strongly negative k1 makes r (1 + k1 r^2) fold back at r = 1/sqrt(3 |k1|): points
  // beyond it would otherwise land inside the image again.
  CameraCalibration c = pinhole();
  c.width = c.height = 4000;
  c.pu = c.pv = 2000;
  c.fu = c.fv = 1000;
  c.distortion_model = DistortionModel::kRadTan;
  c.distortion_coeffs = {-0.5, 0, 0, 0};
  const CameraModel camera(c);
  const double fold = 1 / std::sqrt(1.5);
  EXPECT_TRUE(camera.project({0.95 * fold, 0, 1}));
  EXPECT_FALSE(camera.project({1.6, 0, 1}));  // r_d = 1.6 (1 - 0.5 * 1.6^2) < 0
}

TEST(CameraModel, AccessorsReportTheCalibration) {
  const CameraModel camera(euroc_radtan());
  EXPECT_EQ(camera.width(), 752);
  EXPECT_EQ(camera.height(), 480);
  EXPECT_DOUBLE_EQ(camera.focal_px(), 0.5 * (458.654 + 457.296));
  EXPECT_EQ(camera.calibration().distortion_coeffs.size(), 4u);
}

/// The message of the invalid_argument thrown for `c` (empty when none is thrown).
std::string error_of(const CameraCalibration& c) {
  try {
    CameraModel camera(c);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(CameraModel, BadCalibrationsNameTheField) {
  auto c = euroc_radtan();
  c.fu = 0;
  EXPECT_NE(error_of(c).find("intrinsics.fu"), std::string::npos) << error_of(c);
  c = euroc_radtan();
  c.fv = std::nan("");
  EXPECT_NE(error_of(c).find("intrinsics.fv"), std::string::npos) << error_of(c);
  c = euroc_radtan();
  c.pv = INFINITY;
  EXPECT_NE(error_of(c).find("intrinsics.pv"), std::string::npos) << error_of(c);
  c = euroc_radtan();
  c.width = 0;
  EXPECT_NE(error_of(c).find("resolution"), std::string::npos) << error_of(c);
  c = euroc_radtan();
  c.height = -480;
  EXPECT_NE(error_of(c).find("resolution"), std::string::npos) << error_of(c);
  c = euroc_radtan();
  c.distortion_coeffs.pop_back();
  EXPECT_NE(error_of(c).find("distortion_coeffs"), std::string::npos) << error_of(c);
  c = pinhole();
  c.distortion_coeffs = {0.1};
  EXPECT_NE(error_of(c).find("distortion_coeffs"), std::string::npos) << error_of(c);
  c = equidistant();
  c.distortion_coeffs[2] = std::nan("");
  EXPECT_NE(error_of(c).find("distortion_coeffs[2]"), std::string::npos) << error_of(c);
  c = euroc_radtan();
  c.camera_model = "omni";
  EXPECT_NE(error_of(c).find("camera_model"), std::string::npos) << error_of(c);
  c = euroc_radtan();
  c.distortion_coeffs = {-500, 0, 0, 0};  // folds back 1.5 degrees from the centre
  EXPECT_NE(error_of(c).find("distortion_coeffs"), std::string::npos) << error_of(c);
  EXPECT_EQ(error_of(euroc_radtan()), "");
}

}  // namespace
}  // namespace geoposed::slam
