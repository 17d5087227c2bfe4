// FeatureTracker on real EuRoC frames (tracking ratio, agreement with the ground-truth
// motion), on a rendered smoke session (the epipolar constraint with exact truth), the
// rotation prediction, bad frames and determinism.
#include "geoposed/slam/feature_tracker.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <set>

#include "session_frames.hpp"
#include "temp_dir.hpp"

namespace geoposed::slam {
namespace {

using geoposed::testing::SessionFrames;

/// The EuRoC clip, read once for all tests (nullptr when the shared data is absent).
const SessionFrames* euroc() {
  static const std::optional<SessionFrames> frames = []() -> std::optional<SessionFrames> {
    const auto dir = geoposed::testing::euroc_micro_dir();
    if (!dir) return std::nullopt;
    return geoposed::testing::read_session_frames(*dir);
  }();
  return frames ? &*frames : nullptr;
}

// The shared EuRoC clip is part of the project's fixed data (../shared/data, beside the
// checkout in CI too): its absence is a broken setup, not missing hardware, so it fails.
#define REQUIRE_EUROC()                                                            \
  ASSERT_NE(euroc(), nullptr) << "the shared EuRoC clip is absent (" GEOPOSED_SHARED_DATA_DIR \
                              "/euroc-v1_01-micro): these tests need real camera frames"

/// A 6 s smoke session rendered once (walks from t = 2 s on).
const SessionFrames& smoke() {
  static const SessionFrames frames = [] {
    geoposed::testing::TempDir dir;
    geoposed::testing::simulate_smoke(dir.path(), 6.0);
    return geoposed::testing::read_session_frames(dir.path());
  }();
  return frames;
}

std::vector<TrackedFrame> track_all(const SessionFrames& s, FeatureTrackerConfig config = {}) {
  FeatureTracker tracker(CameraModel(s.cam0), config);
  std::vector<TrackedFrame> out;
  for (std::size_t i = 0; i < s.images.size(); ++i)
    out.push_back(tracker.track(s.t_ns[i], s.images[i]));
  return out;
}

/// How far the tracked bearings of features seen in frames a and b are from what the true
/// relative pose allows, as angles [rad], one per common feature: the angle between f_a and
/// the epipolar plane of f_b (t x R f_b), or, when the camera barely moved (baseline below
/// 1 cm), the angle between f_a and R f_b itself (the zero-baseline epipolar constraint).
std::vector<double> epipolar_errors(const SessionFrames& s, const std::vector<TrackedFrame>& tracks,
                                    std::size_t a, std::size_t b) {
  const Pose T_Ca_Cb = s.T_W_C(tracks[a].t_ns).inverse() * s.T_W_C(tracks[b].t_ns);
  const Eigen::Matrix3d R = T_Ca_Cb.q.toRotationMatrix();
  const Eigen::Vector3d t = T_Ca_Cb.p;
  std::map<std::uint64_t, Eigen::Vector3d> in_a;
  for (const auto& f : tracks[a].features) in_a[f.id] = f.bearing;
  std::vector<double> errors;
  for (const auto& f : tracks[b].features) {
    const auto it = in_a.find(f.id);
    if (it == in_a.end()) continue;
    const Eigen::Vector3d Rf = R * f.bearing;
    if (t.norm() < 0.01) {
      errors.push_back(std::atan2(it->second.cross(Rf).norm(), it->second.dot(Rf)));
    } else {
      const Eigen::Vector3d n = t.cross(Rf).normalized();
      errors.push_back(std::asin(std::min(1.0, std::abs(it->second.dot(n)))));
    }
  }
  return errors;
}

double median(std::vector<double> v) {
  if (v.empty()) return INFINITY;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

/// The share of consecutive pairs that keep >= 50 % of the previous features and >= 30.
double good_pair_share(const std::vector<TrackedFrame>& tracks) {
  int good = 0;
  for (std::size_t i = 1; i < tracks.size(); ++i) {
    const int before = static_cast<int>(tracks[i - 1].features.size());
    if (tracks[i].tracked >= 30 && 2 * tracks[i].tracked >= before) ++good;
  }
  return double(good) / double(tracks.size() - 1);
}

void expect_valid_frame(const TrackedFrame& frame, const CameraModel& camera, int max_features) {
  EXPECT_TRUE(frame.usable);
  EXPECT_EQ(frame.tracked + frame.detected, static_cast<int>(frame.features.size()));
  EXPECT_LE(static_cast<int>(frame.features.size()), max_features);
  std::set<std::uint64_t> ids;
  for (std::size_t i = 0; i < frame.features.size(); ++i) {
    const auto& f = frame.features[i];
    EXPECT_TRUE(ids.insert(f.id).second) << "duplicate id " << f.id;
    EXPECT_TRUE(camera.in_image(f.pixel));
    EXPECT_LT((f.bearing - camera.bearing(f.pixel)).norm(), 1e-12);
    EXPECT_EQ(f.age == 0, static_cast<int>(i) >= frame.tracked);  // tracked first, then new
  }
}

TEST(FeatureTracker, TracksRealEurocFrames) {
  REQUIRE_EUROC();
  const auto tracks = track_all(*euroc());
  ASSERT_EQ(tracks.size(), 95u);
  const CameraModel camera(euroc()->cam0);
  for (const auto& frame : tracks) expect_valid_frame(frame, camera, 200);
  EXPECT_GE(tracks.front().detected, 150) << "the first frame should fill most of the grid";
  EXPECT_GE(good_pair_share(tracks), 0.95);
  // Long tracks exist: the scene is static and the MAV hovers at the start of V1_01.
  int oldest = 0;
  for (const auto& f : tracks.back().features) oldest = std::max(oldest, f.age);
  EXPECT_GE(oldest, 50);
}

TEST(FeatureTracker, EurocTracksAgreeWithTheGroundTruthMotion) {
  REQUIRE_EUROC();
  const auto& s = *euroc();
  const auto tracks = track_all(s);
  std::vector<double> all;
  for (std::size_t a = 0; a + 10 < tracks.size(); a += 5) {
    const auto errors = epipolar_errors(s, tracks, a, a + 10);
    ASSERT_GE(errors.size(), 30u) << "frames " << a << ", " << a + 10;
    all.insert(all.end(), errors.begin(), errors.end());
  }
  // Within half a pixel (0.24 px when written): the ground truth's own accuracy, the
  // camera-IMU calibration and the parallax of a hovering MAV are all below that.
  const double half_px = 0.5 / CameraModel(s.cam0).focal_px();
  EXPECT_LT(median(all), half_px) << "median " << median(all) * CameraModel(s.cam0).focal_px()
                                  << " px over " << all.size();
}

TEST(FeatureTracker, TracksRenderedFramesOnTheEpipolarGeometry) {
  const auto& s = smoke();
  ASSERT_GE(s.images.size(), 55u);
  const auto tracks = track_all(s);
  const CameraModel camera(s.cam0);
  for (const auto& frame : tracks) expect_valid_frame(frame, camera, 200);
  EXPECT_GE(good_pair_share(tracks), 0.95);
  // Walking (from t = 2 s): a baseline of ~13 cm between consecutive frames.
  std::vector<double> all;
  for (std::size_t a = 25; a + 1 < tracks.size(); ++a) {
    const auto errors = epipolar_errors(s, tracks, a, a + 1);
    ASSERT_GE(errors.size(), 30u) << "frames " << a << ", " << a + 1;
    all.insert(all.end(), errors.begin(), errors.end());
  }
  // Exact truth, rendered images: a fifth of a pixel (0.04 px when written).
  const double fifth_px = 0.2 / camera.focal_px();
  EXPECT_LT(median(all), fifth_px)
      << "median " << median(all) * camera.focal_px() << " px over " << all.size();
}

TEST(FeatureTracker, IdsAreNeverReused) {
  REQUIRE_EUROC();
  const auto tracks = track_all(*euroc());
  std::set<std::uint64_t> ended;
  std::set<std::uint64_t> previous;
  for (const auto& frame : tracks) {
    std::set<std::uint64_t> now;
    for (const auto& f : frame.features) {
      EXPECT_FALSE(ended.count(f.id)) << "id " << f.id << " came back";
      now.insert(f.id);
    }
    for (const auto id : previous)
      if (!now.count(id)) ended.insert(id);
    previous = now;
  }
}

TEST(FeatureTracker, IsDeterministic) {
  REQUIRE_EUROC();
  const auto a = track_all(*euroc());
  const auto b = track_all(*euroc());
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].features.size(), b[i].features.size()) << "frame " << i;
    for (std::size_t k = 0; k < a[i].features.size(); ++k) {
      EXPECT_EQ(a[i].features[k].id, b[i].features[k].id);
      EXPECT_EQ(a[i].features[k].pixel, b[i].features[k].pixel);  // bit for bit
      EXPECT_EQ(a[i].features[k].age, b[i].features[k].age);
    }
  }
}

TEST(FeatureTracker, RotationPredictionFollowsAFastTurn) {
  REQUIRE_EUROC();
  // A rectified camera of the EuRoC frame's size, turned by 8 deg about y and 2 deg
  // about z between two frames: the second image is the first warped by K R^T K^-1.
  CameraCalibration c;
  c.fu = c.fv = 458;
  c.pu = 375.5;
  c.pv = 239.5;
  c.width = 752;
  c.height = 480;
  const CameraModel camera(c);
  const Eigen::Matrix3d R_prev_cur = (Eigen::AngleAxisd(8 * std::numbers::pi / 180, Eigen::Vector3d::UnitY()) *
                                      Eigen::AngleAxisd(2 * std::numbers::pi / 180, Eigen::Vector3d::UnitZ()))
                                         .toRotationMatrix();
  Eigen::Matrix3d K;
  K << c.fu, 0, c.pu, 0, c.fv, c.pv, 0, 0, 1;
  const Eigen::Matrix3d H = K * R_prev_cur.transpose() * K.inverse();
  cv::Matx33d Hcv;
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) Hcv(r, k) = H(r, k);
  const cv::Mat first = euroc()->images[0];
  cv::Mat second;
  cv::warpPerspective(first, second, Hcv, first.size(), cv::INTER_LINEAR);

  const auto run = [&](bool predict) {
    FeatureTracker tracker(camera);
    const auto a = tracker.track(0, first);
    const auto b = tracker.track(
        50'000'000, second, predict ? std::optional<Eigen::Matrix3d>(R_prev_cur) : std::nullopt);
    // Survivors that should still be visible, and where they should be.
    int visible = 0, on_target = 0;
    std::map<std::uint64_t, Eigen::Vector2d> moved;
    for (const auto& f : b.features) moved[f.id] = f.pixel;
    for (const auto& f : a.features) {
      const Eigen::Vector3d x = H * Eigen::Vector3d(f.pixel.x(), f.pixel.y(), 1);
      const Eigen::Vector2d expected = x.hnormalized();
      if (!camera.in_image(expected, 15)) continue;
      ++visible;
      const auto it = moved.find(f.id);
      if (it != moved.end() && (it->second - expected).norm() < 1.0) ++on_target;
    }
    return std::make_pair(visible, on_target);
  };
  const auto [visible, with_prediction] = run(true);
  const auto [visible_too, without_prediction] = run(false);
  ASSERT_GE(visible, 60);
  EXPECT_EQ(visible, visible_too);
  EXPECT_GE(with_prediction, 0.7 * visible);  // KLT is translation-only: the warp also shears
  EXPECT_LT(1.1 * without_prediction, with_prediction);
}

TEST(FeatureTracker, BadFramesAreUnusableAndDoNotThrow) {
  REQUIRE_EUROC();
  const auto& s = *euroc();
  FeatureTracker tracker{CameraModel(s.cam0)};
  const auto first = tracker.track(1, s.images[0]);
  ASSERT_TRUE(first.usable);
  ASSERT_GT(first.features.size(), 100u);

  const cv::Mat black(480, 752, CV_8UC1, cv::Scalar(0));
  const cv::Mat wrong_size(240, 376, CV_8UC1, cv::Scalar(128));
  cv::Mat small;
  cv::resize(s.images[1], small, cv::Size(376, 240));
  const cv::Mat floats(480, 752, CV_32FC1, cv::Scalar(0.5));
  for (const cv::Mat& bad : {black, wrong_size, small, cv::Mat(), floats}) {
    TrackedFrame frame;
    EXPECT_NO_THROW(frame = tracker.track(2, bad));
    EXPECT_FALSE(frame.usable);
    EXPECT_TRUE(frame.features.empty());
    EXPECT_EQ(frame.tracked, 0);
    EXPECT_EQ(frame.detected, 0);
  }
  // After a gap the next good frame starts afresh with new ids.
  const auto after = tracker.track(3, s.images[1]);
  EXPECT_TRUE(after.usable);
  EXPECT_EQ(after.tracked, 0);
  EXPECT_GT(after.detected, 100);
  for (const auto& f : after.features) EXPECT_GT(f.id, first.features.back().id);
}

TEST(FeatureTracker, ColourAndSixteenBitFramesAreConvertedToGrey) {
  REQUIRE_EUROC();
  const auto& s = *euroc();
  FeatureTracker grey_tracker{CameraModel(s.cam0)}, other_tracker{CameraModel(s.cam0)};
  for (std::size_t i = 0; i < 6; ++i) {
    cv::Mat other;
    if (i % 3 == 0) cv::cvtColor(s.images[i], other, cv::COLOR_GRAY2BGR);
    if (i % 3 == 1) cv::cvtColor(s.images[i], other, cv::COLOR_GRAY2BGRA);
    if (i % 3 == 2) s.images[i].convertTo(other, CV_16U, 256.0);
    const auto g = grey_tracker.track(s.t_ns[i], s.images[i]);
    const auto c = other_tracker.track(s.t_ns[i], other);
    ASSERT_TRUE(c.usable) << "frame " << i;
    ASSERT_EQ(g.features.size(), c.features.size()) << "frame " << i;
    for (std::size_t k = 0; k < g.features.size(); ++k)
      EXPECT_EQ(g.features[k].pixel, c.features[k].pixel);
  }
}

TEST(FeatureTracker, ResetStartsAfresh) {
  REQUIRE_EUROC();
  const auto& s = *euroc();
  FeatureTracker tracker{CameraModel(s.cam0)};
  tracker.track(s.t_ns[0], s.images[0]);
  EXPECT_GT(tracker.track(s.t_ns[1], s.images[1]).tracked, 100);
  tracker.reset();
  const auto after = tracker.track(s.t_ns[2], s.images[2]);
  EXPECT_EQ(after.tracked, 0);
  EXPECT_GT(after.detected, 100);
}

TEST(FeatureTracker, MinDistanceScalesWithResolution) {
  REQUIRE_EUROC();
  // The same frame at twice the size: features stay >= 2 x 15 x 752/640 px apart, within
  // each frame (detection never puts two closer than min_distance).
  const auto& s = *euroc();
  CameraCalibration big = s.cam0;
  big.width *= 2;
  big.height *= 2;
  big.fu *= 2;
  big.fv *= 2;
  big.pu = 2 * big.pu + 0.5;
  big.pv = 2 * big.pv + 0.5;
  cv::Mat image;
  cv::resize(s.images[0], image, cv::Size(big.width, big.height), 0, 0, cv::INTER_LINEAR);
  FeatureTracker tracker{CameraModel(big)};
  const auto frame = tracker.track(0, image);
  ASSERT_GT(frame.features.size(), 100u);
  const double min_distance = 15.0 * big.width / 640.0;
  double closest = INFINITY;
  for (std::size_t i = 0; i < frame.features.size(); ++i)
    for (std::size_t k = i + 1; k < frame.features.size(); ++k)
      closest = std::min(closest, (frame.features[i].pixel - frame.features[k].pixel).norm());
  EXPECT_GE(closest, min_distance - 1.0);  // the mask is drawn on whole pixels
}

}  // namespace
}  // namespace geoposed::slam
