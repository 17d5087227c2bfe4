// The keyframe policy and the rotation-compensated parallax it and the initialisation use;
// SlamMap's bookkeeping of observations.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "geoposed/slam/keyframe_policy.hpp"
#include "geoposed/slam/slam_map.hpp"

namespace geoposed::slam {
namespace {

constexpr double kDeg = 3.14159265358979 / 180.0;

TEST(KeyframePolicy, EachCriterionAloneMakesAKeyframe) {
  const KeyframePolicyConfig c;
  const KeyframeCandidate quiet{.tracked_points = 90,
                                .last_keyframe_points = 100,
                                .since_last_keyframe_ns = 300'000'000,
                                .median_parallax_rad = 1 * kDeg};
  EXPECT_FALSE(is_new_keyframe(quiet, c));
  KeyframeCandidate few = quiet;
  few.tracked_points = 59;  // < 60 % of 100
  EXPECT_TRUE(is_new_keyframe(few, c));
  KeyframeCandidate late = quiet;
  late.since_last_keyframe_ns = 1'000'000'000;
  EXPECT_TRUE(is_new_keyframe(late, c));
  KeyframeCandidate moved = quiet;
  moved.median_parallax_rad = 5 * kDeg;
  EXPECT_TRUE(is_new_keyframe(moved, c));
  // Never sooner than min_interval_ns, whatever the rest says.
  few.since_last_keyframe_ns = c.min_interval_ns - 1;
  EXPECT_FALSE(is_new_keyframe(few, c));
}

TEST(KeyframePolicy, ParallaxIgnoresPureRotation) {
  // Camera b is camera a turned by 10 deg about y: the same directions in the world.
  const Eigen::Matrix3d R_a_b = Eigen::AngleAxisd(10 * kDeg, Eigen::Vector3d::UnitY()).toRotationMatrix();
  std::map<std::uint64_t, Eigen::Vector3d> a, b;
  for (std::uint64_t i = 0; i < 20; ++i) {
    const Eigen::Vector3d f_a = Eigen::Vector3d(0.02 * i - 0.2, 0.01 * i - 0.1, 1).normalized();
    a[i] = f_a;
    b[i] = R_a_b.transpose() * f_a;
  }
  b[100] = Eigen::Vector3d::UnitZ();  // only in b: not counted
  int common = 0;
  EXPECT_NEAR(median_parallax_rad(a, b, R_a_b, &common), 0.0, 1e-12);
  EXPECT_EQ(common, 20);
  // Without the compensation the turn shows (up to 10 deg: the bearings are off the axis).
  const double uncompensated = median_parallax_rad(a, b, Eigen::Matrix3d::Identity());
  EXPECT_GT(uncompensated, 9.5 * kDeg);
  EXPECT_LE(uncompensated, 10 * kDeg + 1e-12);
  EXPECT_EQ(median_parallax_rad({}, b, R_a_b, &common), 0.0);
  EXPECT_EQ(common, 0);
}

TEST(SlamMap, APointWithFewerThanTwoObservationsIsErased) {
  SlamMap map;
  for (std::uint64_t k = 0; k < 3; ++k) {
    Keyframe kf;
    kf.id = k;
    kf.bearings[7] = Eigen::Vector3d::UnitZ();
    map.add_keyframe(kf);
  }
  Keyframe old;
  old.id = 1;
  EXPECT_THROW(map.add_keyframe(old), std::invalid_argument);
  map.set_point(7, Eigen::Vector3d(1, 2, 3), {2, 0, 0});
  ASSERT_NE(map.point(7), nullptr);
  EXPECT_EQ(map.point(7)->keyframes, (std::vector<std::uint64_t>{0, 2}));
  map.add_observation(7, 1);
  EXPECT_EQ(map.point(7)->keyframes.size(), 3u);
  map.remove_observation(7, 0);
  EXPECT_EQ(map.keyframes().at(0).bearings.count(7), 0u);
  ASSERT_NE(map.point(7), nullptr);
  map.remove_observation(7, 1);
  EXPECT_EQ(map.point(7), nullptr);
  map.set_point(8, Eigen::Vector3d::Zero(), {1});  // one view: not a point
  EXPECT_EQ(map.point(8), nullptr);
}

}  // namespace
}  // namespace geoposed::slam
