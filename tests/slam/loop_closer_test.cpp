// Loop closure (slam-loop): ORB descriptors at tracked features, and LoopCloser on a
// synthetic map with a loop (tests/slam/loop_scene.hpp): a camera round a square that
// sees its first keyframes' points again. The loop is found and verified, merging its
// points and adjusting the map removes most of the drift, a look-alike place elsewhere
// is rejected by the RANSAC verification, and everything is deterministic.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <set>

#include "geoposed/slam/bundle_adjuster.hpp"
#include "geoposed/slam/keyframe_descriptors.hpp"
#include "geoposed/slam/loop_closer.hpp"
#include "loop_scene.hpp"

namespace geoposed::slam {
namespace {

using testing::LoopScene;
using testing::make_loop_scene;

RansacConfig ransac() {
  RansacConfig r;
  r.threshold_rad = 2.0 / 500.0;
  r.max_iterations = 200;
  r.seed = 1;
  return r;
}

std::uint64_t last_id(const LoopScene& s) { return s.map.keyframes().rbegin()->first; }

/// Global BA of the map as VisualSlam's would be without GNSS: reprojection (1 px at
/// focal 500), keyframe 0 fixed (the gauge), relative-pose priors between consecutive
/// keyframes from the map's own (drifted) motion: 5 cm, 0.3 deg.
void adjust(SlamMap& map) {
  BaProblem problem;
  for (const auto& [id, kf] : map.keyframes())
    problem.keyframes.push_back(BaKeyframe{.id = id, .T_W_C = kf.T_W_C, .fixed = id == 0});
  for (const auto& [pid, p] : map.points()) {
    problem.points.push_back(BaPoint{.id = pid, .p_W = p.p_W});
    for (std::uint64_t k : p.keyframes) {
      const Eigen::Vector3d& f = map.keyframes().at(k).bearings.at(pid);
      problem.observations.push_back(BaObservation{
          .keyframe_id = k, .point_id = pid, .xy = f.head<2>() / f.z(), .sigma = 1.0 / 500.0});
    }
  }
  Eigen::Matrix<double, 6, 6> c = Eigen::Matrix<double, 6, 6>::Zero();
  c.diagonal() << 0.05 * 0.05, 0.05 * 0.05, 0.05 * 0.05, 2.7e-5, 2.7e-5, 2.7e-5;
  const Keyframe* previous = nullptr;
  for (const auto& [id, kf] : map.keyframes()) {
    if (previous)
      problem.relative_poses.push_back(
          BaRelativePose{.keyframe_a = previous->id,
                         .keyframe_b = id,
                         .T_Ca_Cb = previous->T_W_C.inverse() * kf.T_W_C,
                         .covariance = c});
    previous = &kf;
  }
  BaOptions options;
  options.max_iterations = 30;
  bundle_adjust(problem, options);
  for (const BaKeyframe& k : problem.keyframes) map.keyframe(k.id).T_W_C = k.T_W_C;
  for (const BaPoint& p : problem.points) map.set_point(p.id, p.p_W, map.point(p.id)->keyframes);
}

/// Mean position error [m] of the keyframes from `from` on.
double error_m(const LoopScene& s, int from) {
  double sum = 0;
  int n = 0;
  for (const auto& [id, kf] : s.map.keyframes()) {
    if (static_cast<int>(id) < from) continue;
    sum += (kf.T_W_C.p - s.T_W_C_true.at(id).p).norm();
    ++n;
  }
  return sum / n;
}

TEST(LoopCloser, FindsTheOldKeyframeOfTheSamePlaceAndVerifiesIt) {
  const LoopScene s = make_loop_scene();
  const std::uint64_t cur = last_id(s);
  LoopCloser closer;
  const std::vector<std::uint64_t> cands = closer.candidates(s.map, cur);
  ASSERT_FALSE(cands.empty());
  // The same place one lap earlier (keyframe cur - lap), give or take one.
  const std::uint64_t same = cur - static_cast<std::uint64_t>(s.lap_keyframes);
  EXPECT_LE(std::abs(static_cast<long>(cands.front()) - static_cast<long>(same)), 1);
  for (std::uint64_t c : cands) EXPECT_LT(c, cur - 20);  // old, not the local window
  const std::optional<LoopClosure> loop = closer.detect(s.map, cur, ransac());
  ASSERT_TRUE(loop);
  EXPECT_EQ(loop->current_keyframe, cur);
  EXPECT_GE(static_cast<int>(loop->merges.size()), closer.config().min_inliers);
  // Every merge pairs two feature ids of one physical point.
  for (const auto& [fid, old_id] : loop->merges)
    EXPECT_EQ(s.point_of_feature.at(fid), s.point_of_feature.at(old_id)) << fid << " " << old_id;
  // The verified pose is the true one (the old points are nearly undrifted), the
  // current estimate is not.
  const Pose& truth = s.T_W_C_true.at(cur);
  EXPECT_LT((loop->T_W_C_verified.p - truth.p).norm(), 0.3);
  EXPECT_GT((s.map.keyframes().at(cur).T_W_C.p - truth.p).norm(), 0.8);
  EXPECT_EQ(closer.stats().verified, 1u);
  EXPECT_GE(closer.stats().candidates_tried, 1u);
}

TEST(LoopCloser, NoCandidatesBeforeTheLoopNorInTheLocalWindow) {
  const LoopScene s = make_loop_scene();
  LoopCloser closer;
  // Half way round: nothing old is near.
  EXPECT_TRUE(closer.candidates(s.map, 32).empty());
  // Keyframes still sharing points with the current one are never candidates.
  const std::uint64_t cur = last_id(s);
  std::set<std::uint64_t> connected;
  for (const auto& [fid, f] : s.map.keyframes().at(cur).bearings)
    if (const MapPoint* p = s.map.point(fid))
      connected.insert(p->keyframes.begin(), p->keyframes.end());
  for (std::uint64_t c : closer.candidates(s.map, cur)) EXPECT_FALSE(connected.count(c)) << c;
}

TEST(LoopCloser, MergingTheLoopAndAdjustingRemovesTheDrift) {
  LoopScene s = make_loop_scene();
  const std::uint64_t cur = last_id(s);
  const int overlap_from = s.lap_keyframes;  // the keyframes past the start
  const double before = error_m(s, overlap_from);

  // Without the loop, the adjustment keeps the drift (the map is locally consistent).
  LoopScene control = make_loop_scene();
  adjust(control.map);
  const double without = error_m(control, overlap_from);

  LoopCloser closer;
  const std::optional<LoopClosure> loop = closer.detect(s.map, cur, ransac());
  ASSERT_TRUE(loop);
  const std::size_t points_before = s.map.points().size();
  const int merged = closer.merge(s.map, *loop);
  EXPECT_EQ(merged, static_cast<int>(loop->merges.size()));
  EXPECT_EQ(closer.stats().closed, 1u);
  EXPECT_LE(s.map.points().size(), points_before);
  // SlamMap's invariant holds, the old ids are gone, the merged points are seen from
  // both ends of the loop.
  for (const auto& [pid, p] : s.map.points()) {
    EXPECT_GE(p.keyframes.size(), 2u);
    for (std::uint64_t k : p.keyframes)
      EXPECT_TRUE(s.map.keyframes().at(k).bearings.count(pid)) << pid;
  }
  for (const auto& [fid, old_id] : loop->merges) {
    EXPECT_EQ(s.map.point(old_id), nullptr);
    const MapPoint* p = s.map.point(fid);
    ASSERT_NE(p, nullptr);
    EXPECT_LT(p->keyframes.front(), cur - 20) << "seen from the old side";
    EXPECT_EQ(p->keyframes.back(), cur);
  }
  adjust(s.map);
  const double after = error_m(s, overlap_from);
  std::cout << "keyframes past the start: error " << before << " m drifted, " << without
            << " m adjusted without the loop, " << after << " m with it\n";
  EXPECT_GT(before, 0.8);
  EXPECT_GT(without, 0.6 * before);
  EXPECT_LT(after, 0.3 * before);
  EXPECT_LT(after, 0.3 * without);
}

TEST(LoopCloser, ALookAlikePlaceIsRejectedByRansac) {
  LoopScene s = make_loop_scene();
  const std::uint64_t cur = last_id(s);
  // Keyframe 40 is on the far side of the square; its points (and its neighbours') get
  // the current keyframe's descriptors: a facade that looks the same somewhere else.
  const std::uint64_t far = 40;
  const Keyframe& current = s.map.keyframes().at(cur);
  std::vector<OrbDescriptor> look;
  for (const auto& [fid, d] : current.descriptors) look.push_back(d);
  std::vector<std::uint64_t> far_points;
  for (std::uint64_t k = far - 2; k <= far + 2; ++k)
    for (const auto& [fid, b] : s.map.keyframes().at(k).bearings)
      if (s.map.point(fid) &&
          std::find(far_points.begin(), far_points.end(), fid) == far_points.end())
        far_points.push_back(fid);
  for (std::size_t i = 0; i < far_points.size() && i < look.size(); ++i)
    for (std::uint64_t k : s.map.point(far_points[i])->keyframes)
      s.map.keyframe(k).descriptors[far_points[i]] = look[i];
  LoopCloser closer;
  const LoopVerification v = closer.verify(s.map, cur, far, ransac());
  EXPECT_FALSE(v.loop);
  EXPECT_EQ(v.rejected, "ransac");
  EXPECT_GE(v.matches, closer.config().min_matches) << "the descriptors do match";
  EXPECT_LT(v.inliers, closer.config().min_inliers);
  // Too far away to be a candidate in the first place; the real loop still verifies.
  for (std::uint64_t c : closer.candidates(s.map, cur)) EXPECT_NE(c, far);
  EXPECT_TRUE(closer.detect(s.map, cur, ransac()));
}

TEST(LoopCloser, IsDeterministic) {
  LoopScene a = make_loop_scene(), b = make_loop_scene();
  LoopCloser ca, cb;
  const auto la = ca.detect(a.map, last_id(a), ransac());
  const auto lb = cb.detect(b.map, last_id(b), ransac());
  ASSERT_TRUE(la && lb);
  EXPECT_EQ(la->old_keyframe, lb->old_keyframe);
  EXPECT_EQ(la->merges, lb->merges);
  EXPECT_EQ(la->T_W_C_verified.p, lb->T_W_C_verified.p);
  EXPECT_EQ(la->T_W_C_verified.q.coeffs(), lb->T_W_C_verified.q.coeffs());
  ca.merge(a.map, *la);
  cb.merge(b.map, *lb);
  ASSERT_EQ(a.map.points().size(), b.map.points().size());
  for (const auto& [pid, p] : a.map.points()) {
    EXPECT_EQ(p.p_W, b.map.points().at(pid).p_W);
    EXPECT_EQ(p.keyframes, b.map.points().at(pid).keyframes);
  }
  // And a different RANSAC seed still finds the same loop.
  LoopScene c = make_loop_scene();
  LoopCloser cc;
  RansacConfig r = ransac();
  r.seed = 99;
  const auto lc = cc.detect(c.map, last_id(c), r);
  ASSERT_TRUE(lc);
  EXPECT_EQ(lc->old_keyframe, la->old_keyframe);
}

TEST(LoopCloser, AfterAClosureTheNextKeyframesWaitMinInterval) {
  LoopScene s = make_loop_scene();
  LoopCloser closer;
  const std::uint64_t cur = last_id(s);
  const auto loop = closer.detect(s.map, cur, ransac());
  ASSERT_TRUE(loop);
  closer.merge(s.map, *loop);
  EXPECT_FALSE(
      closer.detect(s.map, cur - 1, ransac()));  // 1 s later in the other order: within 5 s
}

/// The keyframes [from, to) of `map` and the points they still see twice.
SlamMap sub_map(const SlamMap& map, std::uint64_t from, std::uint64_t to) {
  SlamMap out;
  for (const auto& [id, kf] : map.keyframes())
    if (id >= from && id < to) out.add_keyframe(kf);
  for (const auto& [pid, p] : map.points()) {
    std::vector<std::uint64_t> kfs;
    for (std::uint64_t k : p.keyframes)
      if (k >= from && k < to) kfs.push_back(k);
    out.set_point(pid, p.p_W, kfs);
  }
  return out;
}

TEST(LoopCloser, ClosesAgainstARetiredMap) {
  // Tracking was lost half way round: the first half is a retired map, the rest a new one.
  const LoopScene s = make_loop_scene();
  const std::uint64_t cur = last_id(s);
  const SlamMap old_map = sub_map(s.map, 0, 30), new_map = sub_map(s.map, 30, cur + 1);
  LoopCloser closer;
  EXPECT_FALSE(closer.detect(new_map, cur, ransac())) << "nothing to find in the new map alone";
  closer.archive(old_map);
  const std::optional<LoopClosure> loop = closer.detect(new_map, cur, ransac());
  ASSERT_TRUE(loop);
  EXPECT_TRUE(loop->retired_map);
  EXPECT_LT(loop->old_keyframe, 30u);
  EXPECT_GE(static_cast<int>(loop->merges.size()), closer.config().min_inliers);
  EXPECT_LT((loop->T_W_C_verified.p - s.T_W_C_true.at(cur).p).norm(), 0.3);
  closer.closed_against_retired(*loop, new_map.keyframes().at(cur).t_ns);
  EXPECT_EQ(closer.stats().closed, 1u);
}

cv::Mat noise_image(std::uint64_t seed) {
  cv::Mat img(240, 320, CV_8U);
  cv::RNG rng(seed);
  rng.fill(img, cv::RNG::UNIFORM, 0, 255);
  cv::Mat blurred;
  cv::GaussianBlur(img, blurred, cv::Size(5, 5), 1.5);
  return blurred;
}

Feature feature(std::uint64_t id, double x, double y) {
  Feature f;
  f.id = id;
  f.pixel = Eigen::Vector2d(x, y);
  f.bearing = Eigen::Vector3d::UnitZ();
  return f;
}

TEST(KeyframeDescriptors, OrbAtTheTrackedFeaturesRecognisesTheSamePatch) {
  const cv::Mat img = noise_image(5);
  const std::vector<Feature> fs{feature(7, 100, 100), feature(8, 200, 120), feature(9, 5, 5),
                                feature(10, 315, 100)};
  const DescriptorMap d = compute_descriptors(img, fs);
  EXPECT_TRUE(d.count(7));
  EXPECT_TRUE(d.count(8));
  EXPECT_FALSE(d.count(9)) << "within ORB's border";
  EXPECT_FALSE(d.count(10));
  // The same texture 3 px further right: the same features match, other places do not.
  cv::Mat shifted = cv::Mat::zeros(img.size(), img.type());
  img(cv::Rect(0, 0, img.cols - 3, img.rows))
      .copyTo(shifted(cv::Rect(3, 0, img.cols - 3, img.rows)));
  const DescriptorMap e =
      compute_descriptors(shifted, {feature(7, 103, 100), feature(8, 203, 120)});
  ASSERT_TRUE(e.count(7) && e.count(8));
  EXPECT_LT(hamming_distance(d.at(7), e.at(7)), 40);
  EXPECT_LT(hamming_distance(d.at(8), e.at(8)), 40);
  EXPECT_GT(hamming_distance(d.at(7), e.at(8)), 80);
  EXPECT_EQ(compute_descriptors(img, fs), d);  // deterministic
  // A colour frame gives the grey frame's descriptors.
  cv::Mat bgr;
  cv::cvtColor(img, bgr, cv::COLOR_GRAY2BGR);
  EXPECT_EQ(compute_descriptors(bgr, fs), d);
}

TEST(KeyframeDescriptors, GarbageGivesNone) {
  EXPECT_TRUE(compute_descriptors(cv::Mat(), {feature(1, 50, 50)}).empty());
  EXPECT_TRUE(compute_descriptors(cv::Mat(100, 100, CV_32F, cv::Scalar(0.5)), {feature(1, 50, 50)})
                  .empty());
  EXPECT_TRUE(compute_descriptors(noise_image(1), {feature(1, std::nan(""), 50)}).empty());
  EXPECT_TRUE(compute_descriptors(noise_image(1), {feature(1, -400, 9000)}).empty());
  EXPECT_TRUE(compute_descriptors(noise_image(1), {}).empty());
}

TEST(KeyframeDescriptors, HammingDistance) {
  OrbDescriptor a{}, b{};
  EXPECT_EQ(hamming_distance(a, b), 0);
  b[0] = 0xFF;
  b[31] = 0x01;
  EXPECT_EQ(hamming_distance(a, b), 9);
  b.fill(0xFF);
  EXPECT_EQ(hamming_distance(a, b), 256);
}

}  // namespace
}  // namespace geoposed::slam
