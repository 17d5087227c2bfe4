// slam/geometry: OpenGV RANSAC wrappers and triangulation on synthetic scenes whose
// truth is known (the scenes are drawn from a fixed-seed generator, not recorded).
#include "geoposed/slam/geometry.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>

namespace geoposed::slam {
namespace {

constexpr double kFocalPx = 500.0;
constexpr double kPi = 3.14159265358979323846;

double rotation_error_rad(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return Eigen::AngleAxisd(a.conjugate() * b).angle();
}

double angle_rad(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

Pose make_pose(const Eigen::Vector3d& axis, double angle, const Eigen::Vector3d& p) {
  return Pose{Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis.normalized())), p};
}

// The bearing of p_C, with `noise_px` Gaussian noise on its image-plane coordinates.
Eigen::Vector3d observe(const Eigen::Vector3d& p_C, double noise_px, std::mt19937& rng) {
  Eigen::Vector2d xy = p_C.head<2>() / p_C.z();
  if (noise_px > 0) {
    std::normal_distribution<double> n(0.0, noise_px / kFocalPx);
    xy += Eigen::Vector2d(n(rng), n(rng));
  }
  return Eigen::Vector3d(xy.x(), xy.y(), 1.0).normalized();
}

// Two views of N points: camera 1 at the world origin, camera 2 at T_1_2.
struct TwoViewScene {
  Pose T_1_2;
  std::vector<Eigen::Vector3d> p_1;
  Bearings f1, f2;
  std::set<int> outliers;
};

TwoViewScene make_two_view(int n, double noise_px, std::uint32_t seed,
                           Pose T_1_2 = make_pose({0.2, 1.0, 0.1}, 0.15, {0.6, -0.1, 0.2})) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1), depth(4, 12);
  TwoViewScene s;
  s.T_1_2 = T_1_2;
  const Pose T_2_1 = T_1_2.inverse();
  while (static_cast<int>(s.p_1.size()) < n) {
    const double d = depth(rng);
    const Eigen::Vector3d p_1(0.6 * u(rng) * d, 0.4 * u(rng) * d, d);
    const Eigen::Vector3d p_2 = T_2_1 * p_1;
    if (p_2.z() < 1.0 || std::abs(p_2.x() / p_2.z()) > 0.7 || std::abs(p_2.y() / p_2.z()) > 0.5) {
      continue;
    }
    s.p_1.push_back(p_1);
    s.f1.push_back(observe(p_1, noise_px, rng));
    s.f2.push_back(observe(p_2, noise_px, rng));
  }
  return s;
}

// The RMS over both views of the angle to the (midpoint-)triangulated point: the
// two-view inlier error of geometry.hpp, computed here independently.
double two_view_error_rad(const Pose& T_1_2, const Eigen::Vector3d& f1, const Eigen::Vector3d& f2) {
  const Eigen::Vector3d g = T_1_2.q * f2;
  Eigen::Matrix<double, 3, 2> A;
  A.col(0) = f1;
  A.col(1) = -g;
  const Eigen::Vector2d l = A.colPivHouseholderQr().solve(T_1_2.p);
  const Eigen::Vector3d p_1 = 0.5 * (l(0) * f1 + T_1_2.p + l(1) * g);
  const double e1 = angle_rad(f1, p_1);
  const double e2 = angle_rad(f2, T_1_2.inverse() * p_1);
  return std::sqrt(0.5 * (e1 * e1 + e2 * e2));
}

// Replaces `fraction` of f2 by random bearings that are clear outliers under the true
// model (error > 10 thresholds), so the test does not depend on borderline ones.
void add_two_view_outliers(TwoViewScene& s, double fraction, std::uint32_t seed,
                           double threshold_rad) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  const int count = static_cast<int>(std::lround(fraction * static_cast<double>(s.f1.size())));
  std::vector<int> order(s.f1.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::shuffle(order.begin(), order.end(), rng);
  for (int k = 0; k < count; ++k) {
    const int i = order[k];
    do {
      s.f2[i] = Eigen::Vector3d(0.6 * u(rng), 0.4 * u(rng), 1.0).normalized();
    } while (!(two_view_error_rad(s.T_1_2, s.f1[i], s.f2[i]) > 10 * threshold_rad));
    s.outliers.insert(i);
  }
}

// A camera T_W_C looking at N points in W, far from the origin (ENU metres).
struct AbsoluteScene {
  Pose T_W_C;
  Bearings f_C;
  std::vector<Eigen::Vector3d> p_W;
  std::set<int> outliers;
};

AbsoluteScene make_absolute(int n, double noise_px, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1), depth(3, 15);
  AbsoluteScene s;
  // Camera looking roughly north (z_C along +y_W), level, 1.6 m up, far from the origin.
  const Eigen::Matrix3d R_W_C0 = (Eigen::Matrix3d() << 1, 0, 0, 0, 0, 1, 0, -1, 0).finished();
  s.T_W_C = Pose{Eigen::Quaterniond(R_W_C0) * Eigen::Quaterniond(Eigen::AngleAxisd(
                                                  0.3, Eigen::Vector3d(0.1, 1, 0.2).normalized())),
                 Eigen::Vector3d(152.3, -47.9, 1.6)};
  s.T_W_C.q.normalize();
  while (static_cast<int>(s.p_W.size()) < n) {
    const double d = depth(rng);
    const Eigen::Vector3d p_C(0.6 * u(rng) * d, 0.4 * u(rng) * d, d);
    s.p_W.push_back(s.T_W_C * p_C);
    s.f_C.push_back(observe(p_C, noise_px, rng));
  }
  return s;
}

void add_absolute_outliers(AbsoluteScene& s, double fraction, std::uint32_t seed,
                           double threshold_rad) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  const int count = static_cast<int>(std::lround(fraction * static_cast<double>(s.f_C.size())));
  std::vector<int> order(s.f_C.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::shuffle(order.begin(), order.end(), rng);
  for (int k = 0; k < count; ++k) {
    const int i = order[k];
    do {
      s.f_C[i] = Eigen::Vector3d(0.6 * u(rng), 0.4 * u(rng), 1.0).normalized();
    } while (!(bearing_error_rad(s.T_W_C, s.f_C[i], s.p_W[i]) > 10 * threshold_rad));
    s.outliers.insert(i);
  }
}

std::vector<int> all_but(int n, const std::set<int>& excluded) {
  std::vector<int> out;
  for (int i = 0; i < n; ++i) {
    if (!excluded.count(i)) out.push_back(i);
  }
  return out;
}

// ---------------------------------------------------------------- relative pose

TEST(RelativePoseRansac, NoiseFreeRecoversTheTruePose) {
  const TwoViewScene s = make_two_view(100, 0.0, 7);
  const RelativePoseResult r = relative_pose_ransac(s.f1, s.f2);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_LT(rotation_error_rad(r.T_1_2.q, s.T_1_2.q), 1e-6);
  EXPECT_NEAR(r.T_1_2.p.norm(), 1.0, 1e-12);
  EXPECT_LT(angle_rad(r.T_1_2.p, s.T_1_2.p), 1e-6);
  EXPECT_EQ(r.inliers, all_but(100, {}));
  EXPECT_TRUE(r.error.empty());
  EXPECT_GT(r.median_parallax_rad, 0.01);
}

TEST(RelativePoseRansac, OpenGvConventionIsCamera2InCamera1) {
  // Camera 2 one metre to the right of camera 1 (+x_C1), same orientation: the points
  // move left in image 2, and T_1_2.p must point along +x, not -x.
  const TwoViewScene s = make_two_view(60, 0.0, 3, make_pose({0, 1, 0}, 0.0, {1.0, 0, 0}));
  const RelativePoseResult r = relative_pose_ransac(s.f1, s.f2);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_GT(r.T_1_2.p.x(), 0.999);
  EXPECT_LT(rotation_error_rad(r.T_1_2.q, Eigen::Quaterniond::Identity()), 1e-6);
  // And a rotation about y_C1 by +0.2 rad comes back as +0.2 rad (not its inverse).
  const TwoViewScene s2 = make_two_view(60, 0.0, 4, make_pose({0, 1, 0}, 0.2, {1.0, 0, 0.3}));
  const RelativePoseResult r2 = relative_pose_ransac(s2.f1, s2.f2);
  ASSERT_TRUE(r2.ok) << r2.error;
  const Eigen::AngleAxisd aa(r2.T_1_2.q);
  EXPECT_NEAR((aa.angle() * aa.axis()).y(), 0.2, 1e-6);
}

TEST(RelativePoseRansac, WorksFromSixCorrespondences) {
  for (int n : {6, 7, 8}) {
    const TwoViewScene s = make_two_view(n, 0.0, 11 + n);
    const RelativePoseResult r = relative_pose_ransac(s.f1, s.f2);
    ASSERT_TRUE(r.ok) << n << ": " << r.error;
    EXPECT_LT(rotation_error_rad(r.T_1_2.q, s.T_1_2.q), 1e-6) << n;
    EXPECT_LT(angle_rad(r.T_1_2.p, s.T_1_2.p), 1e-6) << n;
    EXPECT_EQ(static_cast<int>(r.inliers.size()), n);
  }
}

TEST(RelativePoseRansac, HalfPixelNoiseGivesSmallBoundedErrors) {
  double worst_rot = 0, worst_dir = 0;
  for (std::uint32_t seed = 1; seed <= 10; ++seed) {
    const TwoViewScene s = make_two_view(150, 0.5, seed);
    const RelativePoseResult r = relative_pose_ransac(s.f1, s.f2);
    ASSERT_TRUE(r.ok) << seed << ": " << r.error;
    worst_rot = std::max(worst_rot, rotation_error_rad(r.T_1_2.q, s.T_1_2.q));
    worst_dir = std::max(worst_dir, angle_rad(r.T_1_2.p, s.T_1_2.p));
    // 0.5 px noise is well inside the 2 px threshold: nearly every point is an inlier.
    EXPECT_GE(r.inliers.size(), 145u) << seed;
  }
  // 150 points 4-12 m away, 0.65 m baseline, 0.5 px: rotation and translation are
  // partly confused (a narrow view); OpenGV's optimum is within these.
  EXPECT_LT(worst_rot, 1.0e-2);  // < 0.6 deg
  EXPECT_LT(worst_dir, 4.0e-2);  // < 2.3 deg
}

TEST(RelativePoseRansac, RejectsTwentyPercentOutliers) {
  for (double noise_px : {0.0, 0.5}) {
    TwoViewScene s = make_two_view(150, noise_px, 21);
    const RansacConfig config;
    add_two_view_outliers(s, 0.2, 22, config.threshold_rad);
    ASSERT_EQ(s.outliers.size(), 30u);
    const RelativePoseResult r = relative_pose_ransac(s.f1, s.f2, config);
    ASSERT_TRUE(r.ok) << r.error;
    for (int i : r.inliers) EXPECT_FALSE(s.outliers.count(i)) << "outlier " << i << " accepted";
    const std::set<int> found(r.inliers.begin(), r.inliers.end());
    int missed = 0;
    for (int i : all_but(150, s.outliers)) missed += found.count(i) ? 0 : 1;
    EXPECT_LE(missed, noise_px > 0 ? 3 : 0);
    EXPECT_TRUE(std::is_sorted(r.inliers.begin(), r.inliers.end()));
    EXPECT_LT(rotation_error_rad(r.T_1_2.q, s.T_1_2.q), noise_px > 0 ? 1e-2 : 1e-6);
    EXPECT_LT(angle_rad(r.T_1_2.p, s.T_1_2.p), noise_px > 0 ? 4e-2 : 1e-6);
  }
}

TEST(RelativePoseRansac, SameSeedSameResult) {
  TwoViewScene s = make_two_view(150, 0.5, 31);
  add_two_view_outliers(s, 0.3, 32, RansacConfig{}.threshold_rad);
  RansacConfig config;
  config.seed = 0x123456789abcdefULL;
  const RelativePoseResult a = relative_pose_ransac(s.f1, s.f2, config);
  const RelativePoseResult b = relative_pose_ransac(s.f1, s.f2, config);
  ASSERT_TRUE(a.ok);
  EXPECT_EQ(a.inliers, b.inliers);
  EXPECT_EQ(a.T_1_2.q.coeffs(), b.T_1_2.q.coeffs());  // bit for bit
  EXPECT_EQ(a.T_1_2.p, b.T_1_2.p);
}

TEST(RelativePoseRansac, SeedChangesTheSamplesDrawn) {
  // With one iteration and half the correspondences outliers, the model is the first
  // sample's and usually wrong: seeds draw different samples, so the inlier sets differ.
  TwoViewScene s = make_two_view(150, 0.5, 33);
  add_two_view_outliers(s, 0.5, 34, RansacConfig{}.threshold_rad);
  std::set<std::vector<int>> distinct;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    RansacConfig config;
    config.seed = seed;
    config.max_iterations = 1;
    distinct.insert(relative_pose_ransac(s.f1, s.f2, config).inliers);
  }
  EXPECT_GT(distinct.size(), 1u);
}

TEST(RelativePoseRansac, DegenerateInputFailsCleanly) {
  const TwoViewScene s = make_two_view(40, 0.0, 41);
  {  // too few: 5 correspondences have up to 10 exact solutions
    const Bearings f1(s.f1.begin(), s.f1.begin() + 5), f2(s.f2.begin(), s.f2.begin() + 5);
    const RelativePoseResult r = relative_pose_ransac(f1, f2);
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.error.find("at least 6"), std::string::npos) << r.error;
  }
  {  // points on one line in the image (a plane through camera 1's centre)
    Bearings f1, f2;
    for (int i = 0; i < 30; ++i) {
      const Eigen::Vector3d p_1(-1.5 + 0.1 * i, 0.3 * (-1.5 + 0.1 * i), 6.0 + 0.2 * i);
      f1.push_back(p_1.normalized());
      f2.push_back((s.T_1_2.inverse() * p_1).normalized());
    }
    const RelativePoseResult r = relative_pose_ransac(f1, f2);
    EXPECT_FALSE(r.ok);
  }
  {  // sizes differ
    Bearings f2 = s.f2;
    f2.pop_back();
    const RelativePoseResult r = relative_pose_ransac(s.f1, f2);
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.error.find("differ in size (40 vs 39)"), std::string::npos) << r.error;
  }
  {  // NaN and zero bearings are named
    Bearings f2 = s.f2;
    f2[3].x() = std::numeric_limits<double>::quiet_NaN();
    RelativePoseResult r = relative_pose_ransac(s.f1, f2);
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.error.find("f2[3]"), std::string::npos) << r.error;
    Bearings f1 = s.f1;
    f1[7].setZero();
    r = relative_pose_ransac(f1, s.f2);
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.error.find("f1[7]"), std::string::npos) << r.error;
  }
  {  // identical bearings in both views: no motion at all
    const RelativePoseResult r = relative_pose_ransac(s.f1, s.f1);
    EXPECT_FALSE(r.ok);
    EXPECT_FALSE(r.error.empty());
  }
  {  // one bearing repeated: the same point 40 times
    const Bearings f1(40, s.f1[0]), f2(40, s.f2[0]);
    const RelativePoseResult r = relative_pose_ransac(f1, f2);
    EXPECT_FALSE(r.ok);
  }
  {  // a pure rotation: the translation is not observable
    const Eigen::Quaterniond q_12(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitY()));
    Bearings f2;
    for (const auto& f : s.f1) f2.push_back(q_12.conjugate() * f);
    const RelativePoseResult r = relative_pose_ransac(s.f1, f2);
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.error.find("parallax"), std::string::npos) << r.error;
  }
}

// ---------------------------------------------------------------- translation only

TEST(TranslationRansac, TrueRotationRecoversTheDirection) {
  const TwoViewScene s = make_two_view(80, 0.0, 51);
  const RelativePoseResult r = translation_ransac(s.f1, s.f2, s.T_1_2.q.toRotationMatrix());
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_LT(angle_rad(r.T_1_2.p, s.T_1_2.p), 1e-9);
  EXPECT_NEAR(r.T_1_2.p.norm(), 1.0, 1e-12);
  EXPECT_LT(rotation_error_rad(r.T_1_2.q, s.T_1_2.q), 1e-12);  // kept as given
  EXPECT_EQ(r.inliers.size(), 80u);
}

TEST(TranslationRansac, RejectsOutliersWithNoise) {
  TwoViewScene s = make_two_view(150, 0.5, 52);
  add_two_view_outliers(s, 0.2, 53, RansacConfig{}.threshold_rad);
  const RelativePoseResult r = translation_ransac(s.f1, s.f2, s.T_1_2.q.toRotationMatrix());
  ASSERT_TRUE(r.ok) << r.error;
  for (int i : r.inliers) EXPECT_FALSE(s.outliers.count(i)) << "outlier " << i << " accepted";
  EXPECT_GE(r.inliers.size(), 117u);  // 120 true inliers, a few borderline
  EXPECT_LT(angle_rad(r.T_1_2.p, s.T_1_2.p), 2e-2);
}

TEST(TranslationRansac, SameSeedSameResult) {
  TwoViewScene s = make_two_view(150, 0.5, 54);
  add_two_view_outliers(s, 0.3, 55, RansacConfig{}.threshold_rad);
  const Eigen::Matrix3d R = s.T_1_2.q.toRotationMatrix();
  const RelativePoseResult a = translation_ransac(s.f1, s.f2, R);
  const RelativePoseResult b = translation_ransac(s.f1, s.f2, R);
  ASSERT_TRUE(a.ok);
  EXPECT_EQ(a.inliers, b.inliers);
  EXPECT_EQ(a.T_1_2.p, b.T_1_2.p);
}

TEST(TranslationRansac, DegenerateInputFailsCleanly) {
  const TwoViewScene s = make_two_view(20, 0.0, 56);
  const Eigen::Matrix3d R = s.T_1_2.q.toRotationMatrix();
  EXPECT_FALSE(translation_ransac({s.f1[0]}, {s.f2[0]}, R).ok);
  EXPECT_FALSE(translation_ransac(Bearings(20, s.f1[0]), Bearings(20, s.f2[0]), R).ok);
  EXPECT_FALSE(translation_ransac(s.f1, s.f1, Eigen::Matrix3d::Identity()).ok);  // no motion
  const RelativePoseResult not_rotation = translation_ransac(s.f1, s.f2, 2.0 * R);
  EXPECT_FALSE(not_rotation.ok);
  EXPECT_NE(not_rotation.error.find("R_1_2"), std::string::npos) << not_rotation.error;
  Eigen::Matrix3d nan = R;
  nan(1, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(translation_ransac(s.f1, s.f2, nan).ok);
  Bearings f2 = s.f2;
  f2[5] = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  EXPECT_FALSE(translation_ransac(s.f1, f2, R).ok);
}

// ---------------------------------------------------------------- absolute pose

TEST(AbsolutePoseRansac, NoiseFreeRecoversTheCameraInTheWorld) {
  const AbsoluteScene s = make_absolute(100, 0.0, 61);
  const AbsolutePoseResult r = absolute_pose_ransac(s.f_C, s.p_W);
  ASSERT_TRUE(r.ok) << r.error;
  // OpenGV's absolute pose is the camera in the world: T_W_C itself, not T_C_W.
  EXPECT_LT(rotation_error_rad(r.T_W_C.q, s.T_W_C.q), 1e-6);
  EXPECT_LT((r.T_W_C.p - s.T_W_C.p).norm(), 1e-6);
  EXPECT_EQ(r.inliers, all_but(100, {}));
  for (int i = 0; i < 100; ++i) EXPECT_LT(bearing_error_rad(r.T_W_C, s.f_C[i], s.p_W[i]), 1e-7);
}

TEST(AbsolutePoseRansac, HalfPixelNoiseGivesSmallBoundedErrors) {
  double worst_rot = 0, worst_pos = 0;
  for (std::uint32_t seed = 1; seed <= 10; ++seed) {
    const AbsoluteScene s = make_absolute(150, 0.5, 100 + seed);
    const AbsolutePoseResult r = absolute_pose_ransac(s.f_C, s.p_W);
    ASSERT_TRUE(r.ok) << seed << ": " << r.error;
    worst_rot = std::max(worst_rot, rotation_error_rad(r.T_W_C.q, s.T_W_C.q));
    worst_pos = std::max(worst_pos, (r.T_W_C.p - s.T_W_C.p).norm());
    EXPECT_GE(r.inliers.size(), 145u) << seed;
  }
  EXPECT_LT(worst_rot, 2e-3);  // < 0.11 deg
  EXPECT_LT(worst_pos, 0.05);  // 5 cm with points 3-15 m away
}

TEST(AbsolutePoseRansac, RejectsTwentyPercentOutliers) {
  for (double noise_px : {0.0, 0.5}) {
    AbsoluteScene s = make_absolute(150, noise_px, 71);
    const RansacConfig config;
    add_absolute_outliers(s, 0.2, 72, config.threshold_rad);
    const AbsolutePoseResult r = absolute_pose_ransac(s.f_C, s.p_W, config);
    ASSERT_TRUE(r.ok) << r.error;
    for (int i : r.inliers) EXPECT_FALSE(s.outliers.count(i)) << "outlier " << i << " accepted";
    const std::set<int> found(r.inliers.begin(), r.inliers.end());
    int missed = 0;
    for (int i : all_but(150, s.outliers)) missed += found.count(i) ? 0 : 1;
    EXPECT_LE(missed, noise_px > 0 ? 3 : 0);
    EXPECT_TRUE(std::is_sorted(r.inliers.begin(), r.inliers.end()));
    EXPECT_LT(rotation_error_rad(r.T_W_C.q, s.T_W_C.q), noise_px > 0 ? 3e-3 : 1e-6);
    EXPECT_LT((r.T_W_C.p - s.T_W_C.p).norm(), noise_px > 0 ? 0.08 : 1e-6);
  }
}

TEST(AbsolutePoseRansac, SameSeedSameResult) {
  AbsoluteScene s = make_absolute(150, 0.5, 73);
  add_absolute_outliers(s, 0.3, 74, RansacConfig{}.threshold_rad);
  RansacConfig config;
  config.seed = 99;
  const AbsolutePoseResult a = absolute_pose_ransac(s.f_C, s.p_W, config);
  const AbsolutePoseResult b = absolute_pose_ransac(s.f_C, s.p_W, config);
  ASSERT_TRUE(a.ok);
  EXPECT_EQ(a.inliers, b.inliers);
  EXPECT_EQ(a.T_W_C.q.coeffs(), b.T_W_C.q.coeffs());
  EXPECT_EQ(a.T_W_C.p, b.T_W_C.p);
}

TEST(AbsolutePoseRansac, DegenerateInputFailsCleanly) {
  const AbsoluteScene s = make_absolute(30, 0.0, 75);
  {
    const AbsolutePoseResult r = absolute_pose_ransac({s.f_C.begin(), s.f_C.begin() + 3},
                                                      {s.p_W.begin(), s.p_W.begin() + 3});
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.error.find("at least 4"), std::string::npos) << r.error;
  }
  {
    std::vector<Eigen::Vector3d> p_W = s.p_W;
    p_W[2].z() = std::numeric_limits<double>::quiet_NaN();
    const AbsolutePoseResult r = absolute_pose_ransac(s.f_C, p_W);
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.error.find("p_W[2]"), std::string::npos) << r.error;
  }
  {  // every point the same
    const std::vector<Eigen::Vector3d> p_W(30, s.p_W[0]);
    EXPECT_FALSE(absolute_pose_ransac(s.f_C, p_W).ok);
  }
  {  // every bearing the same
    const Bearings f_C(30, s.f_C[0]);
    EXPECT_FALSE(absolute_pose_ransac(f_C, s.p_W).ok);
  }
  {  // points on one line, seen exactly: the rotation about the line is free
    Bearings f_C;
    std::vector<Eigen::Vector3d> p_W;
    for (int i = 0; i < 20; ++i) {
      const Eigen::Vector3d p_C(-2.0 + 0.2 * i, 0.5, 6.0 + 0.1 * i);
      p_W.push_back(s.T_W_C * p_C);
      f_C.push_back(p_C.normalized());
    }
    EXPECT_FALSE(absolute_pose_ransac(f_C, p_W).ok);
  }
}

TEST(RefineAbsolutePose, ConvergesFromAPerturbedStart) {
  const AbsoluteScene s = make_absolute(60, 0.0, 81);
  const Pose start{(s.T_W_C.q * Eigen::Quaterniond(
                                    Eigen::AngleAxisd(0.02, Eigen::Vector3d(1, 2, 3).normalized())))
                       .normalized(),
                   s.T_W_C.p + Eigen::Vector3d(0.1, -0.05, 0.08)};
  const Pose refined = refine_absolute_pose(s.f_C, s.p_W, start);
  EXPECT_LT(rotation_error_rad(refined.q, s.T_W_C.q), 1e-6);
  EXPECT_LT((refined.p - s.T_W_C.p).norm(), 1e-5);
}

TEST(RefineAbsolutePose, NoisyDataReachesTheSameMinimumFromAnyNearbyStart) {
  const AbsoluteScene s = make_absolute(120, 0.5, 83);
  const Pose from_truth = refine_absolute_pose(s.f_C, s.p_W, s.T_W_C);
  const Pose start{(s.T_W_C.q * Eigen::Quaterniond(Eigen::AngleAxisd(
                                    0.03, Eigen::Vector3d(3, -1, 2).normalized())))
                       .normalized(),
                   s.T_W_C.p + Eigen::Vector3d(-0.2, 0.1, 0.15)};
  const Pose from_start = refine_absolute_pose(s.f_C, s.p_W, start);
  EXPECT_LT(rotation_error_rad(from_start.q, from_truth.q), 1e-8);
  EXPECT_LT((from_start.p - from_truth.p).norm(), 1e-7);
  // The minimum is near the truth and fits better than the truth does.
  double at_truth = 0, at_minimum = 0;
  for (int i = 0; i < 120; ++i) {
    at_truth += std::pow(bearing_error_rad(s.T_W_C, s.f_C[i], s.p_W[i]), 2);
    at_minimum += std::pow(bearing_error_rad(from_truth, s.f_C[i], s.p_W[i]), 2);
  }
  EXPECT_LT(at_minimum, at_truth);
  EXPECT_LT((from_truth.p - s.T_W_C.p).norm(), 0.05);
}

TEST(RefineAbsolutePose, UnusableInputReturnsTheStart) {
  const AbsoluteScene s = make_absolute(10, 0.0, 82);
  const Pose start = s.T_W_C * make_pose({0, 0, 1}, 0.01, {0.1, 0, 0});
  auto same = [&](const Pose& p) { return p.q.coeffs() == start.q.coeffs() && p.p == start.p; };
  std::vector<Eigen::Vector3d> short_points(s.p_W.begin(), s.p_W.end() - 1);
  EXPECT_TRUE(same(refine_absolute_pose(s.f_C, short_points, start)));
  EXPECT_TRUE(same(refine_absolute_pose({}, {}, start)));
  Bearings f_C = s.f_C;
  f_C[0].y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(same(refine_absolute_pose(f_C, s.p_W, start)));
}

TEST(BearingError, IsTheAngleToThePoint) {
  const Pose T_W_C = make_pose({0, 0, 1}, 0.5, {10, 20, 1});
  const Eigen::Vector3d p_C(1.0, 0.0, 1.0);  // 45 deg from the optical axis
  EXPECT_NEAR(bearing_error_rad(T_W_C, Eigen::Vector3d::UnitZ(), T_W_C * p_C), kPi / 4, 1e-12);
  EXPECT_NEAR(bearing_error_rad(T_W_C, p_C.normalized(), T_W_C * p_C), 0.0, 1e-12);
  EXPECT_NEAR(bearing_error_rad(T_W_C, -p_C.normalized(), T_W_C * p_C), kPi, 1e-12);
  EXPECT_TRUE(std::isinf(bearing_error_rad(T_W_C, Eigen::Vector3d::UnitZ(), T_W_C.p)));
  EXPECT_TRUE(std::isinf(bearing_error_rad(T_W_C, Eigen::Vector3d::Zero(), T_W_C * p_C)));
}

// ---------------------------------------------------------------- triangulation

std::vector<View> views_of(const Eigen::Vector3d& p_W, const std::vector<Pose>& poses) {
  std::vector<View> views;
  for (const Pose& T_W_C : poses) views.push_back({T_W_C, (T_W_C.inverse() * p_W).normalized()});
  return views;
}

const std::vector<Pose>& three_cameras() {
  // Three cameras along +x_W (ENU), looking north (z_C = +y_W), 0.5 m apart.
  static const std::vector<Pose> poses = [] {
    const Eigen::Quaterniond q_WC((Eigen::Matrix3d() << 1, 0, 0, 0, 0, 1, 0, -1, 0).finished());
    return std::vector<Pose>{
        Pose{q_WC, {300.0, -120.0, 1.5}},
        Pose{q_WC * Eigen::Quaterniond(Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY())),
             {300.5, -120.0, 1.5}},
        Pose{q_WC, {301.0, -119.8, 1.6}}};
  }();
  return poses;
}

TEST(Triangulate, ExactPointFromNoiseFreeViews) {
  const Eigen::Vector3d p_W(300.7, -112.0, 2.3);
  const auto& poses = three_cameras();
  const auto two = triangulate(views_of(p_W, {poses[0], poses[1]}));
  ASSERT_TRUE(two.has_value());
  EXPECT_LT((*two - p_W).norm(), 1e-9);
  const auto three = triangulate(views_of(p_W, poses));
  ASSERT_TRUE(three.has_value());
  EXPECT_LT((*three - p_W).norm(), 1e-9);
  EXPECT_EQ(triangulate_checked(views_of(p_W, poses)).status, TriangulationStatus::kOk);
}

TEST(Triangulate, RejectsLowParallax) {
  const Eigen::Vector3d p_W(300.2, -100.0, 1.5);  // 20 m away
  const auto& poses = three_cameras();
  Pose near = poses[0];
  near.p.x() += 0.05;  // 5 cm baseline at 20 m: 0.14 deg < 1 deg
  const TriangulationResult r = triangulate_checked(views_of(p_W, {poses[0], near}));
  EXPECT_EQ(r.status, TriangulationStatus::kLowParallax) << to_string(r.status);
  EXPECT_FALSE(triangulate(views_of(p_W, {poses[0], near})).has_value());
  // The same pair passes with a lower parallax threshold.
  TriangulationConfig lenient;
  lenient.min_parallax_rad = 1e-3;
  EXPECT_EQ(triangulate_checked(views_of(p_W, {poses[0], near}), lenient).status,
            TriangulationStatus::kOk);
}

TEST(Triangulate, RejectsPointsBehindACamera) {
  const auto& poses = three_cameras();
  // Rays that meet 8 m behind both cameras (south of them).
  const Eigen::Vector3d behind(300.3, -128.0, 1.5);
  std::vector<View> views = views_of(behind, {poses[0], poses[2]});
  for (View& v : views) v.f_C = -v.f_C;
  const TriangulationResult r = triangulate_checked(views);
  EXPECT_EQ(r.status, TriangulationStatus::kBehindCamera) << to_string(r.status);
}

TEST(Triangulate, RejectsLargeErrors) {
  const Eigen::Vector3d p_W(300.7, -112.0, 2.3);
  std::vector<View> views = views_of(p_W, three_cameras());
  // 10 px off (at 500 px focal length) in the middle view only.
  views[1].f_C = (views[1].f_C + Eigen::Vector3d(10.0 / kFocalPx, 0, 0)).normalized();
  const TriangulationResult r = triangulate_checked(views);
  EXPECT_EQ(r.status, TriangulationStatus::kLargeError) << to_string(r.status);
  // 0.5 px off passes the 3 px bound.
  views = views_of(p_W, three_cameras());
  views[1].f_C = (views[1].f_C + Eigen::Vector3d(0.5 / kFocalPx, 0, 0)).normalized();
  const TriangulationResult ok = triangulate_checked(views);
  ASSERT_EQ(ok.status, TriangulationStatus::kOk) << to_string(ok.status);
  EXPECT_LT((ok.p_W - p_W).norm(), 0.1);
}

TEST(Triangulate, RejectsPointsBeyondMaxDepth) {
  const Eigen::Vector3d p_W(300.7, -112.0, 2.3);  // ~8 m away
  TriangulationConfig config;
  config.max_depth_m = 5.0;
  EXPECT_EQ(triangulate_checked(views_of(p_W, three_cameras()), config).status,
            TriangulationStatus::kTooFar);
}

TEST(Triangulate, GarbageInputGivesNoPoint) {
  const Eigen::Vector3d p_W(300.7, -112.0, 2.3);
  const auto& poses = three_cameras();
  EXPECT_EQ(triangulate_checked({}).status, TriangulationStatus::kTooFewViews);
  EXPECT_EQ(triangulate_checked(views_of(p_W, {poses[0]})).status,
            TriangulationStatus::kTooFewViews);
  std::vector<View> views = views_of(p_W, poses);
  views[2].f_C.z() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(triangulate_checked(views).status, TriangulationStatus::kInvalidInput);
  views = views_of(p_W, poses);
  views[0].f_C.setZero();
  EXPECT_EQ(triangulate_checked(views).status, TriangulationStatus::kInvalidInput);
  views = views_of(p_W, poses);
  views[1].T_W_C.p.x() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(triangulate_checked(views).status, TriangulationStatus::kInvalidInput);
  // Identical views (same pose, same bearing): no parallax.
  views = views_of(p_W, {poses[0], poses[0]});
  EXPECT_EQ(triangulate_checked(views).status, TriangulationStatus::kLowParallax);
  EXPECT_STREQ(to_string(TriangulationStatus::kLowParallax), "low parallax");
}

}  // namespace
}  // namespace geoposed::slam
