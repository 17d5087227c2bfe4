// The renderer against the calibration: scene points land where the camera model (and
// OpenCV's own radtan projection) puts them; a rendered checkerboard's detected corners
// agree with the projected 3D corners; OpenCV's essential-matrix estimate between two
// rendered frames recovers the true relative rotation.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "geoposed/core/session_reader.hpp"
#include "geoposed/images/session_images.hpp"
#include "geoposed/simulate/simulator.hpp"
#include "temp_dir.hpp"
#include "test_scenarios.hpp"

namespace geoposed::simulate {
namespace {

cv::Mat camera_matrix(const CameraCalibration& c) {
  return (cv::Mat_<double>(3, 3) << c.fu, 0, c.pu, 0, c.fv, c.pv, 0, 0, 1);
}

TEST(Renderer, ScenePointsProjectOntoThePixelThatDrewThem) {
  Simulator sim(testing::smoke(), SimulateOptions{});
  const Renderer& r = sim.renderer();
  const CameraCalibration& c = sim.scenario().cam0.calibration;
  const Pose T_W_C = sim.T_W_C(6.0);
  const Pose T_C_W = T_W_C.inverse();
  std::vector<cv::Point3d> points;
  std::vector<Eigen::Vector2d> pixels;
  for (int v = 0; v < c.height; v += 37)
    for (int u = 0; u < c.width; u += 41) {
      const auto X = r.hit_point(T_W_C, u + 0.25, v - 0.25);
      if (!X) continue;  // sky
      const Eigen::Vector3d p_C = T_C_W * *X;
      const Eigen::Vector2d px = r.camera().project(p_C);
      EXPECT_NEAR(px.x(), u + 0.25, 1e-6);
      EXPECT_NEAR(px.y(), v - 0.25, 1e-6);
      points.emplace_back(p_C.x(), p_C.y(), p_C.z());
      pixels.push_back(px);
    }
  ASSERT_GT(points.size(), 100u);
  // OpenCV's implementation of the same radtan model agrees.
  std::vector<cv::Point2d> cv_pixels;
  cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), camera_matrix(c),
                    c.distortion_coeffs, cv_pixels);
  for (std::size_t i = 0; i < points.size(); ++i) {
    EXPECT_NEAR(cv_pixels[i].x, pixels[i].x(), 1e-6);
    EXPECT_NEAR(cv_pixels[i].y, pixels[i].y(), 1e-6);
  }
}

// A checkerboard facade 6 m in front of the camera: the rendered image's sub-pixel
// corners are the projections of the board's 3D corners (distortion included).
TEST(Renderer, RenderedCheckerboardCornersMatchTheirProjections) {
  // Board: the plane x = 8 facing west (from (8, 3.6) to (8, -3.6), front to the right),
  // 18 x 14 squares of 0.4 m with a white outer ring: 16 x 12 board squares.
  Scenario s = testing::smoke_with(R"(
scene: {layout: empty, facades: [{from: [8, 3.6], to: [8, -3.6], height_m: 5.6, base_m: 0,
        texture: checker, checker_square_m: 0.4}]}
trajectory: {route: [[0, -5], [0, 5], [-10, 5], [-10, -5]], start_arclength_m: 5,
             corner_radius_m: 1, speed_mps: 0.1, start_still_s: 100, height_m: 2.8,
             imu_mount: tablet, yaw_offset_deg: -93, tilt_up_deg: 3, tremor_deg: 0}
)");
  Simulator sim(s, SimulateOptions{});
  const CameraCalibration& c = s.cam0.calibration;
  const Pose T_W_C = sim.T_W_C(1.0);
  ImagerConfig quiet;
  quiet.read_noise_dn = 0.5;
  quiet.shot_noise_dn = 0.0;
  quiet.vignetting = 0.0;
  Imager imager(quiet, c.width, c.height, 1);
  const cv::Mat image = imager.expose(sim.render_radiance(1.0), 1.0);
  if (const char* dump = std::getenv("GEOPOSED_DUMP_CHECKER")) cv::imwrite(dump, image);
  // Inner corners: 15 x 11 (16 x 12 squares of 0.4 m).
  const cv::Size pattern(15, 11);
  std::vector<cv::Point2f> corners;
  ASSERT_TRUE(cv::findChessboardCorners(
      image, pattern, corners, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE));
  cv::cornerSubPix(image, corners, cv::Size(5, 5), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4));
  // Project every inner corner of the board; match each detection to the nearest.
  const Pose T_C_W = T_W_C.inverse();
  std::vector<Eigen::Vector2d> projected;
  for (int i = 2; i <= 16; ++i)
    for (int j = 2; j <= 12; ++j) {
      const Eigen::Vector3d X_W(8.0, 3.6 - 0.4 * i, 0.4 * j);
      projected.push_back(sim.renderer().camera().project(T_C_W * X_W));
    }
  ASSERT_EQ(corners.size(), projected.size());
  double sum = 0, worst = 0;
  for (const cv::Point2f& d : corners) {
    double best = 1e9;
    for (const Eigen::Vector2d& p : projected)
      best = std::min(best, (p - Eigen::Vector2d(d.x, d.y)).norm());
    sum += best;
    worst = std::max(worst, best);
  }
  EXPECT_LT(sum / corners.size(), 0.1);  // pixels
  EXPECT_LT(worst, 0.3);
}

Eigen::Matrix3d relative_rotation(const std::vector<cv::Point2f>& n1,
                                  const std::vector<cv::Point2f>& n2, double threshold,
                                  Eigen::Vector3d& t_dir) {
  cv::Mat mask, R, t;
  const cv::Mat I = cv::Mat::eye(3, 3, CV_64F);
  const cv::Mat E = cv::findEssentialMat(n1, n2, I, cv::RANSAC, 0.999, threshold, mask);
  cv::recoverPose(E, n1, n2, I, R, t, mask);
  Eigen::Matrix3d R_est;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R_est(i, j) = R.at<double>(i, j);
  t_dir = Eigen::Vector3d(t.at<double>(0), t.at<double>(1), t.at<double>(2)).normalized();
  return R_est;
}

// Two frames 0.5 s apart while the walker pans: features tracked by OpenCV (KLT with a
// forward-backward check) give an essential matrix whose rotation is the true one.
TEST(Renderer, EssentialMatrixRecoversTheTrueRelativeRotation) {
  Simulator sim(testing::smoke(), SimulateOptions{});
  const CameraCalibration& c = sim.scenario().cam0.calibration;
  Imager imager(sim.scenario().cam0.imager, c.width, c.height, 1);
  const double t1 = 8.75, t2 = 9.25;
  const cv::Mat a = imager.expose(sim.render_radiance(t1), t1);
  const cv::Mat b = imager.expose(sim.render_radiance(t2), t2);
  std::vector<cv::Point2f> p1, p2, back;
  cv::goodFeaturesToTrack(a, p1, 1000, 0.01, 7);
  ASSERT_GT(p1.size(), 300u);
  std::vector<unsigned char> ok, ok_back;
  std::vector<float> err;
  cv::calcOpticalFlowPyrLK(a, b, p1, p2, ok, err, cv::Size(21, 21), 4);
  cv::calcOpticalFlowPyrLK(b, a, p2, back, ok_back, err, cv::Size(21, 21), 4);
  std::vector<cv::Point2f> g1, g2;
  for (std::size_t i = 0; i < p1.size(); ++i)
    if (ok[i] && ok_back[i] && cv::norm(back[i] - p1[i]) < 0.3) {
      g1.push_back(p1[i]);
      g2.push_back(p2[i]);
    }
  ASSERT_GT(g1.size(), 150u);
  const cv::Mat K = camera_matrix(c);
  std::vector<cv::Point2f> n1, n2;
  cv::undistortPoints(g1, n1, K, c.distortion_coeffs);
  cv::undistortPoints(g2, n2, K, c.distortion_coeffs);
  // OpenCV's R maps camera-1 coordinates into camera 2: R = R_C2_C1.
  const Pose T_C2_C1 = sim.T_W_C(t2).inverse() * sim.T_W_C(t1);
  const Eigen::Matrix3d R_true = T_C2_C1.q.toRotationMatrix();
  const Eigen::Vector3d t_true = T_C2_C1.p.normalized();
  EXPECT_GT(Eigen::AngleAxisd(R_true).angle() * 180 / std::numbers::pi, 2.0);  // a real rotation
  Eigen::Vector3d t_est;
  const Eigen::Matrix3d R_est = relative_rotation(n1, n2, 0.7 / c.fu, t_est);
  const double err_deg =
      Eigen::AngleAxisd(R_est.transpose() * R_true).angle() * 180 / std::numbers::pi;
  EXPECT_LT(err_deg, 0.2);
  EXPECT_GT(t_true.dot(t_est), std::cos(5.0 * std::numbers::pi / 180));

  // The same with exact correspondences (the renderer's ray casts projected into frame 2
  // through OpenCV's undistortion): the geometry itself is exact.
  std::vector<cv::Point2f> x1, x2;
  const Pose T_C2_W = sim.T_W_C(t2).inverse();
  for (const cv::Point2f& q : g1)
    if (const auto X = sim.renderer().hit_point(sim.T_W_C(t1), q.x, q.y)) {
      const Eigen::Vector2d d = sim.renderer().camera().project(T_C2_W * *X);
      x1.push_back(q);
      x2.emplace_back(static_cast<float>(d.x()), static_cast<float>(d.y()));
    }
  cv::undistortPoints(x1, n1, K, c.distortion_coeffs);
  cv::undistortPoints(x2, n2, K, c.distortion_coeffs);
  const Eigen::Matrix3d R_exact = relative_rotation(n1, n2, 0.05 / c.fu, t_est);
  EXPECT_LT(Eigen::AngleAxisd(R_exact.transpose() * R_true).angle() * 180 / std::numbers::pi, 0.01);
}

}  // namespace
}  // namespace geoposed::simulate

namespace geoposed::simulate {
namespace {

// Frames are stamped mid-exposure on the host clock, shifted by timeshift_cam_imu
// (t_imu = t_cam + timeshift), and session.yaml carries the shift and T_cam_imu.
TEST(Simulator, FrameTimestampsFollowTheTimeshift) {
  Scenario s = testing::smoke_with(R"(
cam0: {rate_hz: 10, resolution: [64, 48], intrinsics: [50, 50, 31.5, 23.5],
       timeshift_cam_imu: 0.0125, start_s: 0.02}
)");
  SimulateOptions o;
  o.duration_s = 1.0;
  Simulator sim(s, o);
  geoposed::testing::TempDir dir;
  sim.write(dir.path());
  const SessionLayout layout = open_session(dir.path());
  ASSERT_TRUE(layout.metadata.calibration.cam0);
  const CameraCalibration& c = *layout.metadata.calibration.cam0;
  EXPECT_DOUBLE_EQ(c.timeshift_cam_imu_s, 0.0125);
  EXPECT_TRUE(c.T_cam_imu.isApprox(sim.T_C_B().isometry(), 1e-12));
  SessionReader reader(layout);
  int k = 0;
  while (auto sample = reader.next())
    if (auto* f = std::get_if<CameraFrame>(&*sample)) {
      EXPECT_EQ(f->t_ns, sim.host_ns(0.02 + k * 0.1) - 12'500'000);
      EXPECT_EQ(load_image(*f).size(), cv::Size(64, 48));
      ++k;
    }
  EXPECT_EQ(k, 10);
}

}  // namespace
}  // namespace geoposed::simulate
