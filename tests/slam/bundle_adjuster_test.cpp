// bundle_adjust() on the synthetic scene (ba_scene.hpp: 10 keyframes on a path, 300
// points, noise-free observations): gauge by fixed keyframes, by GNSS anchors alone, by
// relative poses; gross outliers; determinism; input validation.

#include "geoposed/slam/bundle_adjuster.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cstring>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <stdexcept>

#include "ba_scene.hpp"

namespace geoposed::slam {
namespace {

using testing::make_scene;
using testing::perturb;

double rotation_error(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return Eigen::AngleAxisd(a.conjugate() * b).angle();
}

struct Errors {
  double max_position = 0;  ///< keyframes [m]
  double max_rotation = 0;  ///< keyframes [rad]
  double max_point = 0;     ///< [m]
};

Errors errors(const BaProblem& estimate, const BaProblem& truth) {
  Errors e;
  for (std::size_t k = 0; k < truth.keyframes.size(); ++k) {
    e.max_position = std::max(e.max_position,
                              (estimate.keyframes[k].T_W_C.p - truth.keyframes[k].T_W_C.p).norm());
    e.max_rotation = std::max(
        e.max_rotation, rotation_error(estimate.keyframes[k].T_W_C.q, truth.keyframes[k].T_W_C.q));
  }
  for (std::size_t j = 0; j < truth.points.size(); ++j) {
    e.max_point = std::max(e.max_point, (estimate.points[j].p_W - truth.points[j].p_W).norm());
  }
  return e;
}

BaOptions solve_fully() {
  BaOptions options;
  options.max_iterations = 100;
  return options;
}

TEST(BundleAdjust, SceneIsWellObserved) {
  const BaProblem truth = make_scene(10, 300);
  std::map<std::uint64_t, int> seen;
  for (const auto& o : truth.observations) ++seen[o.point_id];
  EXPECT_EQ(seen.size(), 300u);
  for (const auto& [id, n] : seen) EXPECT_GE(n, 2) << "point " << id;
}

TEST(BundleAdjust, PerturbedPosesAndPointsReturnToTheTruthWithTwoFixedKeyframes) {
  const BaProblem truth = make_scene(10, 300);
  BaProblem problem = truth;
  problem.keyframes[0].fixed = true;
  problem.keyframes[5].fixed = true;
  perturb(problem, 0.03, 0.2, 0.3);
  const Errors before = errors(problem, truth);
  ASSERT_GT(before.max_position, 0.1);
  ASSERT_GT(before.max_point, 0.2);

  const BaReport report = bundle_adjust(problem, solve_fully());
  EXPECT_TRUE(report.converged);
  EXPECT_GT(report.iterations, 0);
  EXPECT_GT(report.initial_cost, 1e6 * report.final_cost);
  EXPECT_TRUE(report.outlier_observations.empty());
  EXPECT_LT(report.reprojection_rms_sigma, 1e-3);
  const Errors after = errors(problem, truth);
  EXPECT_LT(after.max_position, 1e-6);
  EXPECT_LT(after.max_rotation, 1e-7);
  EXPECT_LT(after.max_point, 1e-5);
  // The fixed keyframes did not move at all.
  EXPECT_EQ(problem.keyframes[0].T_W_C.p, truth.keyframes[0].T_W_C.p);
  EXPECT_EQ(problem.keyframes[5].T_W_C.q.coeffs(), truth.keyframes[5].T_W_C.q.coeffs());
}

TEST(BundleAdjust, SparseSchurReachesTheSameSolution) {
  const BaProblem truth = make_scene(10, 300);
  BaProblem problem = truth;
  problem.keyframes[0].fixed = true;
  problem.keyframes[5].fixed = true;
  perturb(problem, 0.03, 0.2, 0.3);
  BaOptions options = solve_fully();
  options.dense_schur_max_keyframes = 0;  // 8 adjusted keyframes > 0: SPARSE_SCHUR
  const BaReport report = bundle_adjust(problem, options);
  EXPECT_TRUE(report.converged);
  const Errors after = errors(problem, truth);
  EXPECT_LT(after.max_position, 1e-6);
  EXPECT_LT(after.max_point, 1e-5);
}

/// Anchors at every keyframe's antenna (lever arm in C), optionally with noise.
void add_gnss(BaProblem& problem, const BaProblem& truth, double sigma, double noise,
              std::uint64_t seed = 3) {
  std::mt19937_64 rng(seed);
  const Eigen::Vector3d p_C_antenna(0.05, -0.25, 0.1);
  for (const auto& kf : truth.keyframes) {
    BaGnssAnchor a;
    a.keyframe_id = kf.id;
    a.p_C_antenna = p_C_antenna;
    a.p_W_antenna = kf.T_W_C * p_C_antenna + testing::uniform_vector(rng, noise);
    a.cov_W = Eigen::Matrix3d::Identity() * sigma * sigma;
    problem.gnss_anchors.push_back(a);
  }
}

/// The truth seen through a similarity: what a monocular map looks like before anchoring.
void apply_similarity(BaProblem& problem, double scale, double yaw, const Eigen::Vector3d& t) {
  const Eigen::Quaterniond q(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  for (auto& kf : problem.keyframes) {
    kf.T_W_C.q = q * kf.T_W_C.q;
    kf.T_W_C.p = scale * (q * kf.T_W_C.p) + t;
  }
  for (auto& pt : problem.points) pt.p_W = scale * (q * pt.p_W) + t;
}

TEST(BundleAdjust, GnssAnchorsAloneFixScaleAndPlacement) {
  const BaProblem truth = make_scene(10, 300);
  BaProblem problem = truth;
  apply_similarity(problem, 0.7, 0.3, Eigen::Vector3d(3.0, -2.0, 1.0));
  perturb(problem, 0.01, 0.05, 0.05);
  add_gnss(problem, truth, 0.03, 0.0);  // exact fixes
  ASSERT_GT(errors(problem, truth).max_position, 2.0);

  const BaReport report = bundle_adjust(problem, solve_fully());
  EXPECT_TRUE(report.converged);
  const Errors after = errors(problem, truth);
  EXPECT_LT(after.max_position, 1e-5);
  EXPECT_LT(after.max_rotation, 1e-6);
  EXPECT_LT(after.max_point, 1e-4);
}

TEST(BundleAdjust, NoisyGnssAnchorsPlaceTheMapToTheirAccuracy) {
  const BaProblem truth = make_scene(10, 300);
  BaProblem problem = truth;
  apply_similarity(problem, 1.4, -0.2, Eigen::Vector3d(-1.0, 4.0, 0.5));
  perturb(problem, 0.01, 0.05, 0.05);
  const double sigma = 0.03;
  add_gnss(problem, truth, sigma, sigma * std::sqrt(3.0));  // uniform: per-axis sd = sigma

  bundle_adjust(problem, solve_fully());
  const Errors after = errors(problem, truth);
  EXPECT_LT(after.max_position, 3 * sigma);
  // Scale: the path's length (9 m end to end) to within the anchors' accuracy.
  const double true_length =
      (truth.keyframes.back().T_W_C.p - truth.keyframes.front().T_W_C.p).norm();
  const double length =
      (problem.keyframes.back().T_W_C.p - problem.keyframes.front().T_W_C.p).norm();
  EXPECT_NEAR(length / true_length, 1.0, 2 * sigma / true_length);
}

std::vector<BaRelativePose> chain(const BaProblem& truth, double sigma_p, double sigma_theta) {
  std::vector<BaRelativePose> out;
  for (std::size_t k = 0; k + 1 < truth.keyframes.size(); ++k) {
    BaRelativePose r;
    r.keyframe_a = truth.keyframes[k].id;
    r.keyframe_b = truth.keyframes[k + 1].id;
    r.T_Ca_Cb = truth.keyframes[k].T_W_C.inverse() * truth.keyframes[k + 1].T_W_C;
    r.covariance.setZero();
    r.covariance.diagonal() << Eigen::Vector3d::Constant(sigma_p * sigma_p),
        Eigen::Vector3d::Constant(sigma_theta * sigma_theta);
    out.push_back(r);
  }
  return out;
}

TEST(BundleAdjust, RelativePosesHoldAChainWithoutObservations) {
  BaProblem truth = make_scene(10, 0);
  ASSERT_TRUE(truth.observations.empty());
  BaProblem problem = truth;
  problem.keyframes[0].fixed = true;
  perturb(problem, 0.1, 0.5, 0.0);
  problem.relative_poses = chain(truth, 0.01, 0.001);
  problem.relative_poses.pop_back();  // the last keyframe: no residual at all
  const Pose untouched = problem.keyframes.back().T_W_C;

  const BaReport report = bundle_adjust(problem, solve_fully());
  EXPECT_TRUE(report.converged);
  EXPECT_EQ(problem.keyframes.back().T_W_C.p, untouched.p);  // nothing held it
  problem.keyframes.pop_back();
  truth.keyframes.pop_back();
  const Errors after = errors(problem, truth);
  EXPECT_LT(after.max_position, 1e-6);
  EXPECT_LT(after.max_rotation, 1e-7);
}

TEST(BundleAdjust, KeyframesWithoutResidualsAreLeftAsTheyAre) {
  BaProblem problem = make_scene(3, 0);
  problem.keyframes[0].fixed = true;
  problem.relative_poses = chain(problem, 0.01, 0.001);
  problem.relative_poses.pop_back();
  problem.keyframes[2].T_W_C.p += Eigen::Vector3d(1, 2, 3);
  const BaProblem before = problem;
  bundle_adjust(problem);
  EXPECT_EQ(problem.keyframes[2].T_W_C.p, before.keyframes[2].T_W_C.p);
  EXPECT_EQ(problem.keyframes[2].T_W_C.q.coeffs(), before.keyframes[2].T_W_C.q.coeffs());
}

TEST(BundleAdjust, RelativePosesFixTheScaleOfAMapWithOneFixedKeyframe) {
  const BaProblem truth = make_scene(10, 300);
  BaProblem problem = truth;
  problem.keyframes[0].fixed = true;
  perturb(problem, 0.02, 0.2, 0.2);
  problem.relative_poses = chain(truth, 0.01, 0.001);
  bundle_adjust(problem, solve_fully());
  const Errors after = errors(problem, truth);
  EXPECT_LT(after.max_position, 1e-6);
  EXPECT_LT(after.max_point, 1e-5);
}

TEST(BundleAdjust, PosePriorPullsAnUnobservedKeyframe) {
  BaProblem problem = make_scene(1, 0);
  BaPosePrior prior;
  prior.keyframe_id = problem.keyframes[0].id;
  prior.T_W_C = testing::scene_keyframe_pose(4);
  prior.covariance = Eigen::Matrix<double, 6, 6>::Identity() * 0.01;
  problem.pose_priors.push_back(prior);
  bundle_adjust(problem, solve_fully());
  EXPECT_LT((problem.keyframes[0].T_W_C.p - prior.T_W_C.p).norm(), 1e-6);
  EXPECT_LT(rotation_error(problem.keyframes[0].T_W_C.q, prior.T_W_C.q), 1e-6);
}

/// A random symmetric positive definite 6x6 covariance with correlations.
Eigen::Matrix<double, 6, 6> random_covariance(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  Eigen::Matrix<double, 6, 6> A;
  for (int i = 0; i < 36; ++i) A(i / 6, i % 6) = testing::uniform(rng, -0.1, 0.1);
  return A * A.transpose() + 1e-3 * Eigen::Matrix<double, 6, 6>::Identity();
}

TEST(BundleAdjust, CovarianceOfAKeyframeHeldByOnePriorIsThePriorsCovariance) {
  // One keyframe, rotated far from the identity, held only by a pose prior: the
  // posterior covariance is the prior's own, in the same convention ([dp W, dtheta C]),
  // cross terms included: this pins Ceres' left tangent carried to C.
  BaProblem problem = make_scene(1, 0);
  problem.keyframes[0].T_W_C = testing::scene_keyframe_pose(4);
  problem.keyframes[0].T_W_C.q =
      Eigen::Quaterniond(Eigen::AngleAxisd(1.1, Eigen::Vector3d(0.3, -0.5, 0.8).normalized()));
  BaPosePrior prior{.keyframe_id = problem.keyframes[0].id,
                    .T_W_C = problem.keyframes[0].T_W_C,
                    .covariance = random_covariance(3)};
  problem.pose_priors.push_back(prior);
  BaOptions options = solve_fully();
  options.covariance_keyframes = {problem.keyframes[0].id, 12345};  // unknown ids: skipped
  const BaReport report = bundle_adjust(problem, options);
  ASSERT_TRUE(report.covariance_error.empty()) << report.covariance_error;
  ASSERT_EQ(report.keyframe_covariances.size(), 1u);
  EXPECT_EQ(report.keyframe_covariances[0].first, problem.keyframes[0].id);
  EXPECT_LT((report.keyframe_covariances[0].second - prior.covariance).norm(),
            1e-7 * prior.covariance.norm());
}

TEST(BundleAdjust, CovarianceOfTwoIndependentPriorsIsHalved) {
  BaProblem problem = make_scene(1, 0);
  problem.keyframes[0].T_W_C.q = Eigen::Quaterniond(Eigen::AngleAxisd(-0.7, Eigen::Vector3d::UnitY()));
  const Eigen::Matrix<double, 6, 6> c = random_covariance(9);
  for (int i = 0; i < 2; ++i)
    problem.pose_priors.push_back(BaPosePrior{.keyframe_id = problem.keyframes[0].id,
                                              .T_W_C = problem.keyframes[0].T_W_C,
                                              .covariance = c});
  BaOptions options = solve_fully();
  options.covariance_keyframes = {problem.keyframes[0].id};
  const BaReport report = bundle_adjust(problem, options);
  ASSERT_EQ(report.keyframe_covariances.size(), 1u);
  EXPECT_LT((report.keyframe_covariances[0].second - 0.5 * c).norm(), 1e-7 * c.norm());
}

TEST(BundleAdjust, CovarianceOfAFreeGaugeIsRefusedNotInvented) {
  // Observations only, nothing fixed: 7 free dimensions, a rank-deficient Jacobian.
  BaProblem problem = make_scene(4, 60);
  BaOptions options = solve_fully();
  options.covariance_keyframes = {problem.keyframes[1].id};
  const BaReport report = bundle_adjust(problem, options);
  EXPECT_TRUE(report.keyframe_covariances.empty());
  EXPECT_FALSE(report.covariance_error.empty());
}

TEST(BundleAdjust, CovarianceShrinksWithGnssAnchorsAndIsSymmetricPositiveDefinite) {
  BaProblem problem = make_scene(10, 300);
  for (auto& kf : problem.keyframes) {
    BaPosePrior prior{.keyframe_id = kf.id, .T_W_C = kf.T_W_C,
                      .covariance = Eigen::Matrix<double, 6, 6>::Identity() * 0.25};
    problem.pose_priors.push_back(prior);
  }
  BaOptions options = solve_fully();
  for (const auto& kf : problem.keyframes) options.covariance_keyframes.push_back(kf.id);
  BaProblem anchored = problem;
  for (const auto& kf : anchored.keyframes)
    anchored.gnss_anchors.push_back(BaGnssAnchor{.keyframe_id = kf.id,
                                                 .p_W_antenna = kf.T_W_C.p,
                                                 .p_C_antenna = Eigen::Vector3d::Zero(),
                                                 .cov_W = Eigen::Matrix3d::Identity() * 0.01,
                                                 .bias_id = std::nullopt});
  const BaReport a = bundle_adjust(problem, options);
  const BaReport b = bundle_adjust(anchored, options);
  ASSERT_EQ(a.keyframe_covariances.size(), 10u) << a.covariance_error;
  ASSERT_EQ(b.keyframe_covariances.size(), 10u) << b.covariance_error;
  for (std::size_t k = 0; k < 10; ++k) {
    const auto& ca = a.keyframe_covariances[k].second;
    const auto& cb = b.keyframe_covariances[k].second;
    EXPECT_LT((ca - ca.transpose()).norm(), 1e-12);
    const double min_eigenvalue =
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>>(cb).eigenvalues().minCoeff();
    EXPECT_GT(min_eigenvalue, 0);
    // Ten priors of 0.5 m (shared by the map through the points) against ten 0.1 m fixes.
    const double trace_a = ca.block(0, 0, 3, 3).trace(), trace_b = cb.block(0, 0, 3, 3).trace();
    EXPECT_LT(trace_b, 0.5 * trace_a);
    EXPECT_LT(trace_b, 3 * 0.01);
  }
}

/// Replaces a fifth of the observations of every point seen 5 times or more (every fifth
/// of them) by one at least 20 sigmas off; returns their indices. (A point seen twice
/// with one observation wrong cannot be told apart from a point elsewhere.)
std::set<int> corrupt(BaProblem& problem) {
  std::mt19937_64 rng(5);
  std::map<std::uint64_t, std::vector<int>> by_point;
  for (std::size_t i = 0; i < problem.observations.size(); ++i) {
    by_point[problem.observations[i].point_id].push_back(static_cast<int>(i));
  }
  std::vector<int> chosen;
  for (const auto& [id, indices] : by_point) {
    if (indices.size() < 5) continue;
    for (std::size_t n = 2; n < indices.size(); n += 5) chosen.push_back(indices[n]);
  }
  std::set<int> corrupted;
  for (const int i : chosen) {
    auto& o = problem.observations[i];
    Eigen::Vector2d offset;
    do {
      offset = Eigen::Vector2d(testing::uniform(rng, -0.2, 0.2), testing::uniform(rng, -0.2, 0.2));
    } while (offset.norm() < 20 * o.sigma);
    o.xy += offset;
    corrupted.insert(i);
  }
  return corrupted;
}

TEST(BundleAdjust, GrossOutliersAreReportedAndDoNotPullTheSolution) {
  const BaProblem truth = make_scene(10, 300);
  BaProblem problem = truth;
  problem.keyframes[0].fixed = true;
  problem.keyframes[5].fixed = true;
  const std::set<int> corrupted = corrupt(problem);
  ASSERT_NEAR(static_cast<double>(corrupted.size()) / problem.observations.size(), 0.2, 0.02);
  perturb(problem, 0.02, 0.1, 0.1);

  const BaReport report = bundle_adjust(problem, solve_fully());
  const std::set<int> reported(report.outlier_observations.begin(),
                               report.outlier_observations.end());
  EXPECT_EQ(reported, corrupted);
  EXPECT_TRUE(
      std::is_sorted(report.outlier_observations.begin(), report.outlier_observations.end()));
  EXPECT_LT(report.reprojection_rms_sigma, 1e-3);
  EXPECT_GT(report.reprojection_rms_sigma_all, 5.0);
  const Errors after = errors(problem, truth);
  EXPECT_LT(after.max_position, 1e-6);
  EXPECT_LT(after.max_point, 1e-5);
}

TEST(BundleAdjust, HuberAloneBoundsTheOutliersPull) {
  const BaProblem truth = make_scene(10, 300);
  BaProblem problem = truth;
  problem.keyframes[0].fixed = true;
  problem.keyframes[5].fixed = true;
  const std::set<int> corrupted = corrupt(problem);
  BaOptions options = solve_fully();
  options.resolve_without_outliers = false;
  BaProblem least_squares = problem;

  const BaReport report = bundle_adjust(problem, options);
  const std::set<int> reported(report.outlier_observations.begin(),
                               report.outlier_observations.end());
  EXPECT_EQ(reported, corrupted);
  options.reprojection_huber = 0;  // plain least squares: the outliers drag the map
  bundle_adjust(least_squares, options);
  const double robust = errors(problem, truth).max_point;
  const double plain = errors(least_squares, truth).max_point;
  EXPECT_LT(robust, 0.25) << "plain " << plain;  // measured 0.115 m (points 7-15 m away)
  EXPECT_GT(plain, 10 * robust);                 // measured 4.1 m
}

TEST(BundleAdjust, TwoRunsAreBitIdentical) {
  BaProblem truth = make_scene(10, 300);
  BaProblem a = truth;
  a.keyframes[0].fixed = true;
  corrupt(a);
  add_gnss(a, truth, 0.05, 0.05);
  a.relative_poses = chain(truth, 0.05, 0.01);
  perturb(a, 0.02, 0.1, 0.1);
  BaProblem b = a;
  BaOptions options;
  options.max_iterations = 7;  // stop mid-way: the path must be the same too
  const BaReport ra = bundle_adjust(a, options);
  const BaReport rb = bundle_adjust(b, options);
  EXPECT_EQ(std::memcmp(&ra.final_cost, &rb.final_cost, sizeof(double)), 0);
  EXPECT_EQ(ra.iterations, rb.iterations);
  EXPECT_EQ(ra.outlier_observations, rb.outlier_observations);
  for (std::size_t k = 0; k < a.keyframes.size(); ++k) {
    EXPECT_EQ(std::memcmp(a.keyframes[k].T_W_C.q.coeffs().data(),
                          b.keyframes[k].T_W_C.q.coeffs().data(), 4 * sizeof(double)),
              0);
    EXPECT_EQ(std::memcmp(a.keyframes[k].T_W_C.p.data(), b.keyframes[k].T_W_C.p.data(),
                          3 * sizeof(double)),
              0);
  }
  for (std::size_t j = 0; j < a.points.size(); ++j) {
    EXPECT_EQ(std::memcmp(a.points[j].p_W.data(), b.points[j].p_W.data(), 3 * sizeof(double)), 0);
  }
}

TEST(BundleAdjust, PointsBehindTheCameraAreOutliersNotCrashes) {
  BaProblem problem = make_scene(4, 20);
  problem.keyframes[0].fixed = true;
  problem.keyframes[1].fixed = true;
  const auto& o = problem.observations[3];
  for (auto& pt : problem.points) {
    if (pt.id == o.point_id) pt.p_W.y() = -20;  // behind every camera (they look along +y)
  }
  const BaReport report = bundle_adjust(problem);
  ASSERT_FALSE(report.outlier_observations.empty());
  EXPECT_NE(std::find(report.outlier_observations.begin(), report.outlier_observations.end(), 3),
            report.outlier_observations.end());
}

void expect_rejected(BaProblem problem, const std::string& item) {
  const BaProblem before = problem;
  try {
    bundle_adjust(problem);
    ADD_FAILURE() << "accepted; expected an error naming " << item;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(item), std::string::npos) << e.what();
  }
  EXPECT_EQ(problem.keyframes[1].T_W_C.p, before.keyframes[1].T_W_C.p);  // unchanged
}

TEST(BundleAdjust, RejectsBadInputNamingTheItem) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  BaProblem good = make_scene(3, 20);
  good.keyframes[0].fixed = true;
  add_gnss(good, good, 0.1, 0.0);
  good.relative_poses = chain(good, 0.1, 0.01);
  good.pose_priors.push_back(
      {good.keyframes[1].id, good.keyframes[1].T_W_C, Eigen::Matrix<double, 6, 6>::Identity()});
  good.keyframes[1].T_W_C.p.x() += 0.5;  // something to adjust

  BaProblem p = good;
  p.observations[2].keyframe_id = 99;
  expect_rejected(p, "observations[2]: unknown keyframe 99");
  p = good;
  p.observations[4].point_id = 42;
  expect_rejected(p, "observations[4]: unknown point 42");
  p = good;
  p.observations[1].xy.x() = nan;
  expect_rejected(p, "observations[1]");
  p = good;
  p.observations[0].sigma = 0;
  expect_rejected(p, "observations[0]: sigma");
  p = good;
  p.points[3].p_W.z() = std::numeric_limits<double>::infinity();
  expect_rejected(p, "points[3]");
  p = good;
  p.points[2].id = p.points[1].id;
  expect_rejected(p, "points[2]: point id");
  p = good;
  p.keyframes[2].id = p.keyframes[0].id;
  expect_rejected(p, "keyframes[2]: keyframe id");
  p = good;
  p.keyframes[2].T_W_C.q.coeffs().setZero();
  expect_rejected(p, "keyframes[2]: quaternion");
  p = good;
  p.gnss_anchors[1].cov_W(2, 2) = -1;
  expect_rejected(p, "gnss_anchors[1]: covariance");
  p = good;
  p.gnss_anchors[0].keyframe_id = 7;
  expect_rejected(p, "gnss_anchors[0]: unknown keyframe 7");
  p = good;
  p.relative_poses[1].covariance(0, 3) = 0.5;  // asymmetric
  expect_rejected(p, "relative_poses[1]: covariance");
  p = good;
  p.relative_poses[0].keyframe_b = 1234;
  expect_rejected(p, "relative_poses[0]: unknown keyframe 1234");
  p = good;
  p.pose_priors[0].covariance.setZero();
  expect_rejected(p, "pose_priors[0]: covariance");
  p = good;
  p.pose_priors[0].T_W_C.p.y() = nan;
  expect_rejected(p, "pose_priors[0]: pose");

  BaProblem ok = good;
  EXPECT_NO_THROW(bundle_adjust(ok));
  BaOptions bad;
  bad.max_iterations = 0;
  ok = good;
  EXPECT_THROW(bundle_adjust(ok, bad), std::invalid_argument);
}

}  // namespace
}  // namespace geoposed::slam
