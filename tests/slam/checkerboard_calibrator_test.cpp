// CheckerboardCalibrator on OpenCV's own sample views (left01..left14.jpg of opencv-doc,
// 9x6 inner corners) and on boards rendered through known cameras (radtan and equi): the
// recovered intrinsics against the truth within bounds that follow from the noise.

#include "geoposed/slam/checkerboard_calibrator.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "checkerboard_render.hpp"
#include "opencv_samples.hpp"

namespace geoposed::slam {
namespace {

namespace fs = std::filesystem;
using testing::CheckerboardRenderer;
using testing::TrueCamera;

TEST(CheckerboardCalibrator, ParsesBoardSizesAndModels) {
  EXPECT_EQ(parse_board_size("9x6"), std::make_pair(9, 6));
  EXPECT_EQ(parse_board_size("7X5"), std::make_pair(7, 5));
  for (const char* bad : {"", "9", "9x", "x6", "9x6x2", "9by6", "1x6", "9x-6", "9.5x6", " 9x6",
                          "101x6"})
    EXPECT_FALSE(parse_board_size(bad)) << bad;
  EXPECT_EQ(parse_lens_model("pinhole-radtan"), LensModel::kPinholeRadTan);
  EXPECT_EQ(parse_lens_model("pinhole-equi"), LensModel::kPinholeEqui);
  EXPECT_FALSE(parse_lens_model("omni-radtan"));
  EXPECT_THROW(CheckerboardCalibrator({1, 6, 0.02}, LensModel::kPinholeRadTan), std::invalid_argument);
  EXPECT_THROW(CheckerboardCalibrator({9, 6, 0.0}, LensModel::kPinholeRadTan), std::invalid_argument);
}

TEST(CheckerboardCalibrator, OpenCvSampleViews) {
  const auto files = testing::opencv_left_views();
  ASSERT_FALSE(files.empty()) << testing::kOpenCvSamplesDir
                               << " has no left01..left14.jpg: scripts/setup installs opencv-doc";
  ASSERT_EQ(files.size(), 13u);
  CheckerboardCalibrator cal({9, 6, 0.025}, LensModel::kPinholeRadTan);
  for (const auto& f : files) EXPECT_TRUE(cal.add_view(f.filename().string(), cv::imread(f.string(), cv::IMREAD_GRAYSCALE))) << f;
  const CalibrationResult r = cal.calibrate();
  ASSERT_EQ(r.views.size(), 13u);
  for (const auto& v : r.views)
    std::cout << fmt::format("{}: used {} rms {:.3f} {}\n", v.name, v.used, v.rms_px, v.rejected_because);
  std::cout << fmt::format("rms {:.4f} px, K {} {} {} {}, d {}\n", r.rms_px, r.camera.fu, r.camera.fv,
                           r.camera.pu, r.camera.pv, fmt::join(r.camera.distortion_coeffs, " "));
  EXPECT_GE(r.views_used, 12);
  EXPECT_LT(r.rms_px, 0.5);
  EXPECT_EQ(r.camera.width, 640);
  EXPECT_EQ(r.camera.height, 480);
  // OpenCV's own result on these views (opencv-doc's left_intrinsics.yml, written by its
  // calibration sample with a fixed aspect ratio and k3 free): fu = fv = 535.9,
  // pu 342.3, pv 235.6. Other flags move the focal length by a few pixels.
  EXPECT_NEAR(r.camera.fu, 535.9, 8.0);
  EXPECT_NEAR(r.camera.fv, 535.9, 8.0);
  EXPECT_NEAR(r.camera.pu, 342.3, 6.0);
  EXPECT_NEAR(r.camera.pv, 235.6, 6.0);
  ASSERT_EQ(r.camera.distortion_coeffs.size(), 4u);
  EXPECT_LT(r.camera.distortion_coeffs[0], -0.1);  // strong barrel distortion
}

// A lens of a 640x480 machine-vision camera with a 4 mm lens (barrel distortion), and a
// fisheye of ~150 degrees diagonal; principal points off the centre on purpose.
TrueCamera radtan_camera() {
  return {LensModel::kPinholeRadTan, {640, 480}, 521.0, 518.5, 323.7, 238.2,
          {-0.28, 0.075, 0.0009, -0.0006}};
}
TrueCamera equi_camera() {
  return {LensModel::kPinholeEqui, {640, 480}, 255.0, 254.0, 318.4, 243.1,
          {-0.015, 0.025, -0.012, 0.002}};
}

/// `n` views of a 9x6 board of 40 mm squares, blurred (0.7 px) with noise of 2 grey levels.
std::vector<cv::Mat> synthetic_views(const TrueCamera& cam, int n, double z_min, double z_max,
                                     unsigned seed) {
  const CheckerboardRenderer renderer(cam, 9, 6, 0.04);
  std::vector<cv::Mat> views;
  unsigned k = 0;
  for (const auto& [rvec, tvec] : renderer.poses(n, z_min, z_max, 40.0, seed))
    views.push_back(renderer.degrade(renderer.render(rvec, tvec), 0.7, 2.0, seed * 100 + k++));
  EXPECT_EQ(static_cast<int>(views.size()), n);
  return views;
}

/// Each recovered value within 5 sigma of the truth, where sigma is the fit's own
/// uncertainty from its residuals (the noise), plus a floor for the renderer's
/// sub-sampling (1/3 px steps: a bias far below the noise, bounded here at 0.05 px in
/// focal length and principal point, 1e-3 in a coefficient).
void expect_recovered(const CalibrationResult& r, const TrueCamera& truth) {
  const double est[4] = {r.camera.fu, r.camera.fv, r.camera.pu, r.camera.pv};
  const double tru[4] = {truth.fu, truth.fv, truth.pu, truth.pv};
  ASSERT_EQ(r.intrinsics_sigma.size(), 4u);
  ASSERT_EQ(r.distortion_sigma.size(), 4u);
  ASSERT_EQ(r.camera.distortion_coeffs.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    EXPECT_GT(r.intrinsics_sigma[static_cast<std::size_t>(i)], 0.0);
    EXPECT_LT(r.intrinsics_sigma[static_cast<std::size_t>(i)], 1.0) << "intrinsic " << i;
    EXPECT_NEAR(est[i], tru[i], 5 * r.intrinsics_sigma[static_cast<std::size_t>(i)] + 0.05)
        << "intrinsic " << i << " sigma " << r.intrinsics_sigma[static_cast<std::size_t>(i)];
  }
  for (std::size_t i = 0; i < 4; ++i)
    EXPECT_NEAR(r.camera.distortion_coeffs[i], truth.d[i], 5 * r.distortion_sigma[i] + 1e-3)
        << "coefficient " << i << " sigma " << r.distortion_sigma[i];
}

void print(const CalibrationResult& r) {
  for (const auto& v : r.views)
    std::cout << fmt::format("  {}: used {} rms {:.3f} {}\n", v.name, v.used, v.rms_px, v.rejected_because);
  std::cout << fmt::format("rms {:.4f} px, used {}, K {:.3f} {:.3f} {:.3f} {:.3f} (sigma {:.3f}), d {:.5f} (sigma {:.5f})\n", r.rms_px,
                           r.views_used, r.camera.fu, r.camera.fv, r.camera.pu, r.camera.pv,
                           fmt::join(r.intrinsics_sigma, " "),
                           fmt::join(r.camera.distortion_coeffs, " "),
                           fmt::join(r.distortion_sigma, " "));
}

TEST(CheckerboardCalibrator, RecoversARenderedRadtanCamera) {
  const TrueCamera truth = radtan_camera();
  CheckerboardCalibrator cal({9, 6, 0.04}, LensModel::kPinholeRadTan);
  int k = 0;
  for (const cv::Mat& v : synthetic_views(truth, 15, 0.45, 0.9, 7))
    EXPECT_TRUE(cal.add_view(fmt::format("view{:02}", k++), v));
  const CalibrationResult r = cal.calibrate();
  print(r);
  EXPECT_EQ(r.views_used, 15);
  EXPECT_EQ(r.outlier_rounds, 0);
  EXPECT_LT(r.rms_px, 0.2);  // blur and 2 grey levels of noise: corners to a tenth of a pixel
  expect_recovered(r, truth);
  EXPECT_EQ(r.camera.distortion_model, DistortionModel::kRadTan);
}

TEST(CheckerboardCalibrator, RecoversARenderedEquidistantCamera) {
  const TrueCamera truth = equi_camera();
  CheckerboardCalibrator cal({9, 6, 0.04}, LensModel::kPinholeEqui);
  int k = 0;
  for (const cv::Mat& v : synthetic_views(truth, 15, 0.35, 0.7, 11))
    cal.add_view(fmt::format("view{:02}", k++), v);
  const CalibrationResult r = cal.calibrate();
  print(r);
  // Boards near the image's rim are bent by the lens: the detectors may miss a few.
  EXPECT_GE(r.views_used, 12);
  EXPECT_LT(r.rms_px, 0.2);
  expect_recovered(r, truth);
  EXPECT_EQ(r.camera.distortion_model, DistortionModel::kEquidistant);
}

TEST(CheckerboardCalibrator, RejectsAnOutlierViewAndNamesIt) {
  // 11 views of the camera, and one of the same board through a lens with much less
  // distortion (as if another camera's image slipped in): no pose explains its corners.
  const TrueCamera truth = radtan_camera();
  TrueCamera other = truth;
  other.d = {-0.05, 0.0, 0.0, 0.0};
  CheckerboardCalibrator cal({9, 6, 0.04}, LensModel::kPinholeRadTan);
  int k = 0;
  for (const cv::Mat& v : synthetic_views(truth, 11, 0.45, 0.9, 21))
    cal.add_view(fmt::format("view{:02}", k++), v);
  const auto odd = synthetic_views(other, 1, 0.4, 0.45, 5);
  cal.add_view("odd.png", odd.at(0));
  const CalibrationResult r = cal.calibrate();
  print(r);
  ASSERT_EQ(r.views.size(), 12u);
  EXPECT_EQ(r.views_used, 11);
  EXPECT_GE(r.outlier_rounds, 1);
  const CalibrationView& v = r.views.back();
  EXPECT_EQ(v.name, "odd.png");
  EXPECT_FALSE(v.used);
  EXPECT_NE(v.rejected_because.find("outlier"), std::string::npos) << v.rejected_because;
  EXPECT_GT(v.rms_px, CheckerboardCalibrator::kOutlierFloorPx);
  expect_recovered(r, truth);
}

TEST(CheckerboardCalibrator, ViewsWithoutTheBoardOrOfAnotherSizeAreRejectedAndNamed) {
  const TrueCamera truth = radtan_camera();
  CheckerboardCalibrator cal({9, 6, 0.04}, LensModel::kPinholeRadTan);
  const auto views = synthetic_views(truth, 5, 0.45, 0.9, 3);
  EXPECT_FALSE(cal.add_view("blank.png", cv::Mat(480, 640, CV_8U, cv::Scalar(128))));
  for (std::size_t i = 0; i < views.size(); ++i)
    EXPECT_TRUE(cal.add_view(fmt::format("view{}", i), views[i]));
  cv::Mat small;
  cv::resize(views[0], small, cv::Size(320, 240), 0, 0, cv::INTER_AREA);
  EXPECT_FALSE(cal.add_view("small.png", small));
  const CalibrationResult r = cal.calibrate();
  EXPECT_EQ(r.views_used, 5);
  EXPECT_EQ(r.views.front().rejected_because, "no 9x6 checkerboard found");
  EXPECT_EQ(r.views.back().rejected_because, "image size 320x240 differs from the first image's 640x480");
}

TEST(CheckerboardCalibrator, TooFewViewsIsAnErrorNamingTheRejected) {
  const TrueCamera truth = radtan_camera();
  CheckerboardCalibrator cal({9, 6, 0.04}, LensModel::kPinholeRadTan);
  const auto views = synthetic_views(truth, 3, 0.45, 0.9, 4);
  for (std::size_t i = 0; i < views.size(); ++i) cal.add_view(fmt::format("view{}", i), views[i]);
  cal.add_view("grey.png", cv::Mat(480, 640, CV_8U, cv::Scalar(90)));
  try {
    cal.calibrate();
    FAIL() << "calibrated from 3 views";
  } catch (const CalibrationError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("3 of 4 images usable, need at least 4"), std::string::npos) << what;
    EXPECT_NE(what.find("grey.png: no 9x6 checkerboard found"), std::string::npos) << what;
  }
  // A board larger than the one in the views is found in none of them.
  CheckerboardCalibrator none({10, 7, 0.04}, LensModel::kPinholeEqui);
  for (const cv::Mat& v : views) EXPECT_FALSE(none.add_view("v", v));
  EXPECT_THROW(none.calibrate(), CalibrationError);
}

}  // namespace
}  // namespace geoposed::slam
