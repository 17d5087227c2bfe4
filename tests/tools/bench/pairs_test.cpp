// The two-file comparison (`bench --estimate --reference`) on hand-made cases: evo's
// association, path pair selection, statistics, Umeyama recovery, APE and RPE figures
// computed by hand, and the checked TUM reader's errors.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "geoposed/bench/pairs.hpp"
#include "geoposed/bench/tum_checked.hpp"
#include "geoposed/core/error.hpp"
#include "temp_dir.hpp"

namespace geoposed::bench {
namespace {

using geoposed::testing::TempDir;
using geoposed::testing::write_file;

constexpr double kDeg = std::numbers::pi / 180.0;

Eigen::Quaterniond yaw(double rad) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(rad, Eigen::Vector3d::UnitZ()));
}

TumTrajectory traj(const std::vector<std::pair<double, Pose>>& rows, const std::string& name) {
  TumTrajectory t;
  t.file = name;
  for (const auto& [s, pose] : rows) {
    t.poses.push_back({from_seconds(s), pose});
    t.lines.push_back(t.lines.size() + 1);
  }
  return t;
}

void expect_rel(double actual, double expected, const char* what) {
  EXPECT_NEAR(actual, expected, 1e-6 * std::max(1e-12, std::abs(expected))) << what;
}

TEST(PairsAssociation, NearestOfTheLongerWithinMaxDiffInclusive) {
  // ref shorter: each ref stamp takes the nearest estimate stamp.
  const std::vector<TimestampNs> ref = {0, 100'000'000, 200'000'000, 300'000'000};
  const std::vector<TimestampNs> est = {4'000'000, 105'000'000, 214'900'000, 300'000'000,
                                        500'000'000};
  const MatchedIndices m = match_timestamps(ref, est, 10'000'000);
  EXPECT_EQ(m.ref, (std::vector<std::size_t>{0, 1, 3}));
  EXPECT_EQ(m.est, (std::vector<std::size_t>{0, 1, 3}));
  // Exactly max_diff apart is associated (evo: diff <= max_diff); a tie takes the earlier.
  const MatchedIndices tie = match_timestamps({0, 20'000'000}, {10'000'000}, 10'000'000);
  EXPECT_EQ(tie.ref, (std::vector<std::size_t>{0}));
  EXPECT_EQ(tie.est, (std::vector<std::size_t>{0}));
  EXPECT_TRUE(match_timestamps({0}, {10'000'001}, 10'000'000).ref.empty());
  // Equal lengths: evo walks the estimate (the second trajectory).
  const MatchedIndices eq = match_timestamps({0, 10, 1000}, {6, 600, 1003}, 5);
  EXPECT_EQ(eq.est, (std::vector<std::size_t>{0, 2}));
  EXPECT_EQ(eq.ref, (std::vector<std::size_t>{1, 2}));
}

TEST(PairsSelection, ConsecutivePairsByPathAsEvo) {
  // Steps 0.5, 0.7, 0.1, 1.2, 0.5, 1.1 along x, delta 1: the path reaches 1 at index 2
  // (1.2), again at 4 (0.1 + 1.2), again at 6 (0.5 + 1.1). Index 0 is never a start.
  const std::vector<Eigen::Vector3d> p = {{0, 0, 0},   {0.5, 0, 0}, {1.2, 0, 0}, {1.3, 0, 0},
                                          {2.5, 0, 0}, {3.0, 0, 0}, {4.1, 0, 0}};
  const auto pairs = pairs_by_path(p, 1.0);
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[0], std::make_pair(std::size_t{2}, std::size_t{4}));
  EXPECT_EQ(pairs[1], std::make_pair(std::size_t{4}, std::size_t{6}));
  // Exactly the delta counts (>=); a path shorter than two deltas gives no pair.
  EXPECT_EQ(pairs_by_path({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}, 1.0).size(), 1u);
  EXPECT_TRUE(pairs_by_path({{0, 0, 0}, {1, 0, 0}, {1.5, 0, 0}}, 1.0).empty());
  // The path is travelled length, not displacement: there and back.
  const auto back = pairs_by_path({{0, 0, 0}, {1, 0, 0}, {0, 0, 0}, {1, 0, 0}}, 2.0);
  ASSERT_EQ(back.size(), 0u);  // reaches 2 at index 2 only once
}

TEST(PairsStats, AsNumpy) {
  const PairStats s = pair_stats({0.4, 0.1, 0.3, 0.2});
  EXPECT_EQ(s.count, 4u);
  expect_rel(s.rmse, std::sqrt(0.075), "rmse");
  expect_rel(s.mean, 0.25, "mean");
  expect_rel(s.median, 0.25, "median");
  expect_rel(s.std, std::sqrt(0.0125), "std (ddof 0)");
  expect_rel(s.min, 0.1, "min");
  expect_rel(s.max, 0.4, "max");
  expect_rel(s.sse, 0.3, "sse");
  EXPECT_EQ(pair_stats({3.0, 1.0, 2.0}).median, 2.0);
  EXPECT_TRUE(std::isnan(pair_stats({}).rmse));
}

TEST(PairsAlignment, RecoversAKnownSimilarityAndRigidTransform) {
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(3.0, -7.5, 12.25);
  for (const double s : {1.0, 1.7}) {
    std::vector<std::pair<double, Pose>> est_rows, ref_rows;
    for (int k = 0; k < 30; ++k) {
      const Eigen::Vector3d p(std::cos(0.4 * k) * 5, std::sin(0.3 * k) * 3, 0.1 * k * k);
      const Eigen::Quaterniond q = yaw(0.1 * k);
      est_rows.push_back({0.1 * k, Pose{q, p}});
      ref_rows.push_back({0.1 * k, Pose{Eigen::Quaterniond(R) * q, s * (R * p) + t}});
    }
    PairsOptions o;
    o.alignment = s == 1.0 ? AlignmentMethod::kSe3 : AlignmentMethod::kSim3;
    const PairsReport r = evaluate_pairs(traj(est_rows, "e"), traj(ref_rows, "r"), o);
    EXPECT_EQ(r.matched, 30u);
    EXPECT_NEAR(r.alignment.scale, s, 1e-9);
    EXPECT_LT((r.alignment.R - R).norm(), 1e-9);
    EXPECT_LT((r.alignment.t - t).norm(), 1e-9);
    EXPECT_LT(r.ape_m.max, 1e-9);
    EXPECT_LT(r.rotation_deg.max, 1e-6);
    EXPECT_FALSE(r.alignment.degenerate);
  }
}

TEST(PairsApe, HandComputedTranslationAndRotation) {
  // Reference along x; the estimate off by 0.1, 0.2, 0.3, 0.4 m in y; the last pose
  // yawed by 10 deg. Not aligned.
  std::vector<std::pair<double, Pose>> ref, est;
  for (int k = 0; k < 4; ++k) {
    ref.push_back({1.0 * k, Pose{Eigen::Quaterniond::Identity(), {1.0 * k, 0, 0}}});
    est.push_back({1.0 * k + 0.003, Pose{k == 3 ? yaw(10 * kDeg) : Eigen::Quaterniond::Identity(),
                                         {1.0 * k, 0.1 * (k + 1), 0}}});
  }
  const PairsReport r = evaluate_pairs(traj(est, "e"), traj(ref, "r"), PairsOptions{});
  EXPECT_EQ(r.matched, 4u);
  expect_rel(r.ape_m.rmse, std::sqrt(0.075), "ape rmse");
  expect_rel(r.ape_m.mean, 0.25, "ape mean");
  expect_rel(r.ape_m.std, std::sqrt(0.0125), "ape std");
  expect_rel(r.ape_m.max, 0.4, "ape max");
  expect_rel(r.rotation_deg.max, 10.0, "rotation max");
  expect_rel(r.rotation_deg.rmse, 10.0 / 2.0, "rotation rmse = sqrt(100/4)");
  expect_rel(r.rotation_deg.mean, 2.5, "rotation mean");
}

TEST(PairsRpe, HandComputedOnePair) {
  // Estimate: P0 = I at 0; P1 at (1,0,0) yawed 90 deg; P2 at (1,1.5,0) yawed 120 deg.
  // Reference: identity orientations at (0,0,0), (1,0,0), (2,0,0).
  // Path on the estimate with delta 1: index 1 (1 m), index 2 (1.5 m) -> one pair (1, 2).
  // Q_rel = (I, (1,0,0)); P_rel = (Rz(30), Rz(-90) (0,1.5,0)) = (Rz(30), (1.5,0,0));
  // E = Q_rel^-1 P_rel = (Rz(30), (0.5,0,0)): 0.5 m and 30 deg.
  const std::vector<std::pair<double, Pose>> est = {
      {0.0, Pose{}}, {1.0, Pose{yaw(90 * kDeg), {1, 0, 0}}}, {2.0, Pose{yaw(120 * kDeg), {1, 1.5, 0}}}};
  const std::vector<std::pair<double, Pose>> ref = {
      {0.0, Pose{}}, {1.0, Pose{Eigen::Quaterniond::Identity(), {1, 0, 0}}},
      {2.0, Pose{Eigen::Quaterniond::Identity(), {2, 0, 0}}}};
  PairsOptions o;
  o.rpe_deltas_m = {1.0, 3.0};
  const PairsReport r = evaluate_pairs(traj(est, "e"), traj(ref, "r"), o);
  ASSERT_EQ(r.rpe.size(), 2u);
  ASSERT_EQ(r.rpe[0].pairs, 1u);
  EXPECT_EQ(r.rpe[0].ids[0], std::make_pair(std::size_t{1}, std::size_t{2}));
  expect_rel(r.rpe[0].translation_m.rmse, 0.5, "rpe translation");
  expect_rel(r.rpe[0].rotation_deg.rmse, 30.0, "rpe rotation");
  EXPECT_EQ(r.rpe[1].pairs, 0u);  // 2.5 m of path: no pair of 3 m
  EXPECT_TRUE(std::isnan(r.rpe[1].translation_m.rmse));
  EXPECT_FALSE(r.notes.empty());
  // Pairs from the reference, delta 2: its path reaches 2 m only at index 2, one chosen
  // index and so no pair.
  o.pairs_from_reference = true;
  o.rpe_deltas_m = {2.0};
  EXPECT_EQ(evaluate_pairs(traj(est, "e"), traj(ref, "r"), o).rpe[0].pairs, 0u);
}

TEST(PairsRpe, Sim3ScaleAppliesBeforeThePairSelection) {
  // The estimate is the reference at half scale: after sim3 it is exact, and its path
  // (in reference metres) gives the pairs the reference gives.
  std::vector<std::pair<double, Pose>> ref, est;
  for (int k = 0; k <= 10; ++k) {
    const Eigen::Vector3d p(1.0 * k, 0.2 * k * k, 0);
    ref.push_back({0.1 * k, Pose{yaw(0.05 * k), p}});
    est.push_back({0.1 * k, Pose{yaw(0.05 * k), 0.5 * p}});
  }
  PairsOptions o;
  o.alignment = AlignmentMethod::kSim3;
  o.rpe_deltas_m = {3.0};
  const PairsReport a = evaluate_pairs(traj(est, "e"), traj(ref, "r"), o);
  o.pairs_from_reference = true;
  const PairsReport b = evaluate_pairs(traj(est, "e"), traj(ref, "r"), o);
  EXPECT_NEAR(a.alignment.scale, 2.0, 1e-9);
  EXPECT_EQ(a.rpe[0].ids, b.rpe[0].ids);
  EXPECT_GT(a.rpe[0].pairs, 2u);
  EXPECT_LT(a.rpe[0].translation_m.max, 1e-9);
}

TEST(PairsErrors, NoOverlapAndTooFewForTheAlignment) {
  const auto a = traj({{0.0, Pose{}}, {1.0, Pose{}}}, "est.tum");
  const auto b = traj({{5.0, Pose{}}, {6.0, Pose{}}}, "ref.tum");
  try {
    evaluate_pairs(a, b, PairsOptions{});
    FAIL() << "no overlap accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("est.tum"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("ref.tum"), std::string::npos) << e.what();
  }
  PairsOptions o;
  o.alignment = AlignmentMethod::kSe3;
  EXPECT_THROW(evaluate_pairs(a, a, o), InputError);
}

std::string read_error(const std::filesystem::path& file) {
  try {
    read_tum_checked(file);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(TumChecked, ReadsAndRejectsWithFileAndLine) {
  TempDir dir;
  write_file(dir / "ok.tum",
             "# timestamp tx ty tz qx qy qz qw\n\n1.5 1 2 3 0 0 0 2\n1.6\t1 2 3 0 0 0 1\n");
  const TumTrajectory t = read_tum_checked(dir / "ok.tum");
  ASSERT_EQ(t.poses.size(), 2u);
  EXPECT_EQ(t.poses[0].t_ns, 1'500'000'000);
  EXPECT_EQ(t.lines, (std::vector<std::size_t>{3, 4}));
  EXPECT_NEAR(t.poses[0].pose.q.w(), 1.0, 1e-15);  // normalised

  // Found by fuzz.reference: components near the double range overflowed the norm to
  // infinity and "normalised" to a zero quaternion; they are a rotation like any other.
  write_file(dir / "huge.tum", "0 0 0 0 0 0 1e200 1e200\n");
  const TumTrajectory huge = read_tum_checked(dir / "huge.tum");
  EXPECT_NEAR(huge.poses[0].pose.q.norm(), 1.0, 1e-12);
  EXPECT_NEAR(huge.poses[0].pose.q.z(), std::sqrt(0.5), 1e-12);

  const std::string p = (dir / "x.tum").string();
  auto case_of = [&](const std::string& text) {
    write_file(dir / "x.tum", text);
    return read_error(dir / "x.tum");
  };
  std::string e = case_of("0 0 0 0 0 0 0 1\n1 nan 0 0 0 0 0 1\n");
  EXPECT_NE(e.find(p + ":2:"), std::string::npos) << e;
  EXPECT_NE(e.find("tx"), std::string::npos) << e;
  e = case_of("0 0 0 0 0 0 0 1\n1 0 0 inf 0 0 0 1\n");
  EXPECT_NE(e.find(p + ":2:"), std::string::npos) << e;
  e = case_of("0 0 0 0 0 0 0 1\n2 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n");
  EXPECT_NE(e.find(p + ":3:"), std::string::npos) << e;
  EXPECT_NE(e.find("goes back"), std::string::npos) << e;
  EXPECT_NE(e.find("line 2"), std::string::npos) << e;
  e = case_of("0 0 0 0 0 0 0 1\n# c\n0.000 0 0 0 0 0 0 1\n");
  EXPECT_NE(e.find(p + ":3:"), std::string::npos) << e;
  EXPECT_NE(e.find("repeats"), std::string::npos) << e;
  e = case_of("0 0 0 0 0 0 0 1\n1 0 0 0 0 0 0\n");
  EXPECT_NE(e.find(p + ":2: expected 8 fields"), std::string::npos) << e;
  e = case_of("0 0 0 0 0 0 0 0\n");
  EXPECT_NE(e.find(p + ":1: zero quaternion"), std::string::npos) << e;
  e = case_of("0 0 x 0 0 0 0 1\n");
  EXPECT_NE(e.find(p + ":1: ty 'x' is not a number"), std::string::npos) << e;
  e = case_of("");
  EXPECT_NE(e.find(p + ": no poses"), std::string::npos) << e;
  e = case_of("# only a comment\n");
  EXPECT_NE(e.find("no poses"), std::string::npos) << e;
  EXPECT_NE(read_error(dir / "missing.tum").find("cannot open"), std::string::npos);
}

}  // namespace
}  // namespace geoposed::bench
