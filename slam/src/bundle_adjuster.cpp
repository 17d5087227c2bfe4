#include "geoposed/slam/bundle_adjuster.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include "geoposed/slam/residuals/gnss_anchor_error.hpp"
#include "geoposed/slam/residuals/gnss_bias_gauss_markov_error.hpp"
#include "geoposed/slam/residuals/gnss_bias_prior_error.hpp"
#include "geoposed/slam/residuals/gnss_biased_anchor_error.hpp"
#include "geoposed/slam/residuals/pose_prior_error.hpp"
#include "geoposed/slam/residuals/relative_pose_error.hpp"
#include "geoposed/slam/residuals/reprojection_error.hpp"
#include "geoposed/slam/residuals/whitening.hpp"

namespace geoposed::slam {
namespace {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

[[noreturn]] void fail(const std::string& item, const std::string& what) {
  throw std::invalid_argument("bundle_adjust: " + item + ": " + what);
}

std::string item_name(const char* list, std::size_t index) {
  return std::string(list) + "[" + std::to_string(index) + "]";
}

void check_pose(const Pose& T, const std::string& item) {
  if (!T.q.coeffs().allFinite() || !T.p.allFinite()) fail(item, "pose is not finite");
  if (!(T.q.norm() > 1e-6)) fail(item, "quaternion has zero norm");
}

template <int N>
Eigen::Matrix<double, N, N> whitening(const Eigen::Matrix<double, N, N>& covariance,
                                      const std::string& item) {
  auto S = residuals::sqrt_information<N>(covariance);
  if (!S) fail(item, "covariance is not finite, symmetric and positive definite");
  return *S;
}

/// The validated problem: index of each keyframe/point id, whitening of each prior.
struct Indexed {
  std::unordered_map<std::uint64_t, std::size_t> keyframe;
  std::unordered_map<std::uint64_t, std::size_t> point;
  std::unordered_map<std::uint64_t, std::size_t> bias;
  std::vector<Eigen::Matrix3d> gnss_S;
  std::vector<Eigen::Matrix3d> link_S;
  std::vector<Eigen::Matrix3d> bias_prior_S;
  std::vector<Matrix6d> relative_S;
  std::vector<Matrix6d> prior_S;
};

std::size_t find_keyframe(const Indexed& ix, std::uint64_t id, const std::string& item) {
  const auto it = ix.keyframe.find(id);
  if (it == ix.keyframe.end()) fail(item, "unknown keyframe " + std::to_string(id));
  return it->second;
}

Indexed validate(const BaProblem& problem, const BaOptions& options) {
  if (options.max_iterations < 1) fail("options.max_iterations", "must be at least 1");
  if (!(options.reprojection_huber >= 0) || !std::isfinite(options.reprojection_huber)) {
    fail("options.reprojection_huber", "must be finite and >= 0 (0: no robust loss)");
  }
  if (!(options.gnss_cauchy >= 0) || !std::isfinite(options.gnss_cauchy)) {
    fail("options.gnss_cauchy", "must be finite and >= 0 (0: no robust loss)");
  }
  if (!(options.outlier_sigmas > 0)) fail("options.outlier_sigmas", "must be > 0");

  Indexed ix;
  for (std::size_t i = 0; i < problem.keyframes.size(); ++i) {
    const auto item = item_name("keyframes", i);
    check_pose(problem.keyframes[i].T_W_C, item);
    if (!ix.keyframe.emplace(problem.keyframes[i].id, i).second) {
      fail(item, "keyframe id " + std::to_string(problem.keyframes[i].id) + " repeated");
    }
  }
  for (std::size_t i = 0; i < problem.points.size(); ++i) {
    const auto item = item_name("points", i);
    if (!problem.points[i].p_W.allFinite()) fail(item, "p_W is not finite");
    if (!ix.point.emplace(problem.points[i].id, i).second) {
      fail(item, "point id " + std::to_string(problem.points[i].id) + " repeated");
    }
  }
  for (std::size_t i = 0; i < problem.observations.size(); ++i) {
    const auto& o = problem.observations[i];
    const auto item = item_name("observations", i);
    find_keyframe(ix, o.keyframe_id, item);
    if (!ix.point.count(o.point_id)) fail(item, "unknown point " + std::to_string(o.point_id));
    if (!o.xy.allFinite()) fail(item, "xy is not finite");
    if (!(o.sigma > 0) || !std::isfinite(o.sigma)) fail(item, "sigma must be finite and > 0");
  }
  for (std::size_t i = 0; i < problem.gnss_biases.size(); ++i) {
    const auto item = item_name("gnss_biases", i);
    if (!problem.gnss_biases[i].b_W.allFinite()) fail(item, "b_W is not finite");
    if (!ix.bias.emplace(problem.gnss_biases[i].id, i).second) {
      fail(item, "bias id " + std::to_string(problem.gnss_biases[i].id) + " repeated");
    }
  }
  const auto find_bias = [&](std::uint64_t id, const std::string& item) {
    if (!ix.bias.count(id)) fail(item, "unknown bias " + std::to_string(id));
  };
  for (std::size_t i = 0; i < problem.gnss_bias_links.size(); ++i) {
    const auto& l = problem.gnss_bias_links[i];
    const auto item = item_name("gnss_bias_links", i);
    find_bias(l.bias_a, item);
    find_bias(l.bias_b, item);
    if (l.bias_a == l.bias_b) fail(item, "bias_a == bias_b");
    if (!(l.phi > 0 && l.phi <= 1)) fail(item, "phi must be in (0, 1]");
    ix.link_S.push_back(whitening<3>(l.covariance, item));
  }
  for (std::size_t i = 0; i < problem.gnss_bias_priors.size(); ++i) {
    const auto& p = problem.gnss_bias_priors[i];
    const auto item = item_name("gnss_bias_priors", i);
    find_bias(p.bias_id, item);
    if (!p.b_prior_W.allFinite()) fail(item, "b_prior_W is not finite");
    ix.bias_prior_S.push_back(whitening<3>(p.covariance, item));
  }
  for (std::size_t i = 0; i < problem.gnss_anchors.size(); ++i) {
    const auto& a = problem.gnss_anchors[i];
    const auto item = item_name("gnss_anchors", i);
    find_keyframe(ix, a.keyframe_id, item);
    if (a.bias_id) find_bias(*a.bias_id, item);
    if (!a.p_W_antenna.allFinite() || !a.p_C_antenna.allFinite()) {
      fail(item, "antenna position is not finite");
    }
    ix.gnss_S.push_back(whitening<3>(a.cov_W, item));
  }
  for (std::size_t i = 0; i < problem.relative_poses.size(); ++i) {
    const auto& r = problem.relative_poses[i];
    const auto item = item_name("relative_poses", i);
    find_keyframe(ix, r.keyframe_a, item);
    find_keyframe(ix, r.keyframe_b, item);
    if (r.keyframe_a == r.keyframe_b) fail(item, "keyframe_a == keyframe_b");
    check_pose(r.T_Ca_Cb, item);
    ix.relative_S.push_back(whitening<6>(r.covariance, item));
  }
  for (std::size_t i = 0; i < problem.pose_priors.size(); ++i) {
    const auto& p = problem.pose_priors[i];
    const auto item = item_name("pose_priors", i);
    find_keyframe(ix, p.keyframe_id, item);
    check_pose(p.T_W_C, item);
    ix.prior_S.push_back(whitening<6>(p.covariance, item));
  }
  return ix;
}

Pose normalised(Pose T) {
  T.q.normalize();
  return T;
}

/// The whitened reprojection error of one observation at the current values, or nullopt
/// when the point is not in front of the camera.
std::optional<Eigen::Vector2d> reprojection_residual(const BaProblem& problem, const Indexed& ix,
                                                     const BaObservation& o) {
  const auto& kf = problem.keyframes[ix.keyframe.at(o.keyframe_id)];
  const auto& pt = problem.points[ix.point.at(o.point_id)];
  const residuals::ReprojectionError error(o.xy, o.sigma);
  Eigen::Vector2d r;
  if (!error(kf.T_W_C.q.coeffs().data(), kf.T_W_C.p.data(), pt.p_W.data(), r.data())) {
    return std::nullopt;
  }
  return r;
}

/// BaOptions::covariance_keyframes: Ceres' Covariance on the final problem. Ceres'
/// quaternion tangent is on the left and half the angle (EigenQuaternionManifold:
/// q' = [cos|d|, sin|d| d/|d|] q = Exp(2 d) q, d in W), so the rotation vector is
/// dtheta_C = 2 R_WC^T d.
void compute_covariances(ceres::Problem& ceres_problem, BaProblem& problem, const Indexed& ix,
                         const std::vector<ceres::ResidualBlockId>& observation_block,
                         const std::vector<std::uint64_t>& ids, BaReport& report) {
  // A point seen from fewer than two places (one observation left, or rays less than
  // kMinCovarianceParallaxRad apart: a camera standing still) has a direction its
  // observations do not fix: held at its estimate, or the Jacobian is rank-deficient.
  constexpr double kMinCovarianceParallaxRad = 0.5 * 3.14159265358979 / 180.0;
  std::vector<std::optional<Eigen::Vector3d>> first_ray(problem.points.size());
  std::vector<double> parallax(problem.points.size(), 0.0);
  for (std::size_t i = 0; i < problem.observations.size(); ++i) {
    if (!observation_block[i]) continue;
    const BaObservation& o = problem.observations[i];
    const std::size_t p = ix.point.at(o.point_id);
    const Eigen::Vector3d ray =
        (problem.points[p].p_W - problem.keyframes[ix.keyframe.at(o.keyframe_id)].T_W_C.p).normalized();
    if (!first_ray[p]) {
      first_ray[p] = ray;
    } else {
      parallax[p] = std::max(parallax[p], std::acos(std::clamp(first_ray[p]->dot(ray), -1.0, 1.0)));
    }
  }
  for (std::size_t p = 0; p < problem.points.size(); ++p) {
    double* block = problem.points[p].p_W.data();
    if (!ceres_problem.HasParameterBlock(block) || ceres_problem.IsParameterBlockConstant(block))
      continue;
    if (parallax[p] < kMinCovarianceParallaxRad) ceres_problem.SetParameterBlockConstant(block);
  }
  std::vector<std::size_t> keyframes;
  std::vector<std::pair<const double*, const double*>> pairs;
  for (const std::uint64_t id : ids) {
    const auto it = ix.keyframe.find(id);
    if (it == ix.keyframe.end()) continue;
    BaKeyframe& kf = problem.keyframes[it->second];
    const double* q = kf.T_W_C.q.coeffs().data();
    const double* p = kf.T_W_C.p.data();
    if (kf.fixed || !ceres_problem.HasParameterBlock(q)) continue;
    keyframes.push_back(it->second);
    pairs.emplace_back(q, q);
    pairs.emplace_back(p, p);
    pairs.emplace_back(p, q);
  }
  if (keyframes.empty()) return;
  ceres::Covariance::Options covariance_options;
  covariance_options.algorithm_type = ceres::SPARSE_QR;
  covariance_options.num_threads = 1;
  covariance_options.apply_loss_function = true;
  ceres::Covariance covariance(covariance_options);
  if (!covariance.Compute(pairs, &ceres_problem)) {
    report.covariance_error =
        "Ceres Covariance::Compute failed (rank-deficient Jacobian: a free gauge or an "
        "unobservable point)";
    return;
  }
  for (const std::size_t k : keyframes) {
    const BaKeyframe& kf = problem.keyframes[k];
    const double* q = kf.T_W_C.q.coeffs().data();
    const double* p = kf.T_W_C.p.data();
    Eigen::Matrix<double, 3, 3, Eigen::RowMajor> qq, pp, pq;
    if (!covariance.GetCovarianceBlockInTangentSpace(q, q, qq.data()) ||
        !covariance.GetCovarianceBlockInTangentSpace(p, p, pp.data()) ||
        !covariance.GetCovarianceBlockInTangentSpace(p, q, pq.data())) {
      report.covariance_error = "Ceres Covariance: a block could not be read";
      report.keyframe_covariances.clear();
      return;
    }
    // dtheta_C = 2 R^T d: the rotation block times 4 (carried to C), cross terms times 2.
    const Eigen::Matrix3d R = 2.0 * kf.T_W_C.q.normalized().toRotationMatrix();
    Matrix6d c;
    c.topLeftCorner<3, 3>() = pp;
    c.topRightCorner<3, 3>() = pq * R;
    c.bottomLeftCorner<3, 3>() = (pq * R).transpose();
    c.bottomRightCorner<3, 3>() = R.transpose() * qq * R;
    report.keyframe_covariances.emplace_back(kf.id, 0.5 * (c + c.transpose()));
  }
}

}  // namespace

BaReport bundle_adjust(BaProblem& problem, const BaOptions& options) {
  const Indexed ix = validate(problem, options);
  for (auto& kf : problem.keyframes) kf.T_W_C = normalised(kf.T_W_C);

  ceres::Problem::Options problem_options;
  problem_options.enable_fast_removal = true;  // the second solve drops outliers
  ceres::Problem ceres_problem(problem_options);
  // One instance of each loss and of the manifold, shared: the problem owns them (and
  // deletes each once).
  ceres::LossFunction* huber =
      options.reprojection_huber > 0 ? new ceres::HuberLoss(options.reprojection_huber) : nullptr;
  ceres::LossFunction* cauchy =
      options.gnss_cauchy > 0 ? new ceres::CauchyLoss(options.gnss_cauchy) : nullptr;
  auto* quaternion_manifold = new ceres::EigenQuaternionManifold;
  bool manifold_used = false;

  auto q_block = [&](std::size_t k) { return problem.keyframes[k].T_W_C.q.coeffs().data(); };
  auto p_block = [&](std::size_t k) { return problem.keyframes[k].T_W_C.p.data(); };
  auto b_block = [&](std::size_t i) { return problem.gnss_biases[i].b_W.data(); };

  BaReport report;
  std::vector<bool> excluded(problem.observations.size(), false);
  std::vector<ceres::ResidualBlockId> observation_block(problem.observations.size(), nullptr);
  for (std::size_t i = 0; i < problem.observations.size(); ++i) {
    const auto& o = problem.observations[i];
    if (!reprojection_residual(problem, ix, o)) {  // behind the camera: no residual
      excluded[i] = true;
      continue;
    }
    const std::size_t k = ix.keyframe.at(o.keyframe_id);
    observation_block[i] = ceres_problem.AddResidualBlock(
        residuals::ReprojectionError::create(o.xy, o.sigma), huber, q_block(k), p_block(k),
        problem.points[ix.point.at(o.point_id)].p_W.data());
  }
  for (std::size_t i = 0; i < problem.gnss_anchors.size(); ++i) {
    const auto& a = problem.gnss_anchors[i];
    const std::size_t k = ix.keyframe.at(a.keyframe_id);
    if (a.bias_id) {
      ceres_problem.AddResidualBlock(
          residuals::GnssBiasedAnchorError::create(a.p_W_antenna, a.p_C_antenna, ix.gnss_S[i]),
          cauchy, q_block(k), p_block(k), b_block(ix.bias.at(*a.bias_id)));
    } else {
      ceres_problem.AddResidualBlock(
          residuals::GnssAnchorError::create(a.p_W_antenna, a.p_C_antenna, ix.gnss_S[i]), cauchy,
          q_block(k), p_block(k));
    }
  }
  for (std::size_t i = 0; i < problem.gnss_bias_links.size(); ++i) {
    const auto& l = problem.gnss_bias_links[i];
    ceres_problem.AddResidualBlock(
        residuals::GnssBiasGaussMarkovError::create(l.phi, ix.link_S[i]), nullptr,
        b_block(ix.bias.at(l.bias_a)), b_block(ix.bias.at(l.bias_b)));
  }
  for (std::size_t i = 0; i < problem.gnss_bias_priors.size(); ++i) {
    const auto& p = problem.gnss_bias_priors[i];
    ceres_problem.AddResidualBlock(
        residuals::GnssBiasPriorError::create(p.b_prior_W, ix.bias_prior_S[i]), nullptr,
        b_block(ix.bias.at(p.bias_id)));
  }
  for (std::size_t i = 0; i < problem.relative_poses.size(); ++i) {
    const auto& r = problem.relative_poses[i];
    const std::size_t a = ix.keyframe.at(r.keyframe_a);
    const std::size_t b = ix.keyframe.at(r.keyframe_b);
    ceres_problem.AddResidualBlock(
        residuals::RelativePoseError::create(normalised(r.T_Ca_Cb), ix.relative_S[i]), nullptr,
        q_block(a), p_block(a), q_block(b), p_block(b));
  }
  for (std::size_t i = 0; i < problem.pose_priors.size(); ++i) {
    const auto& p = problem.pose_priors[i];
    const std::size_t k = ix.keyframe.at(p.keyframe_id);
    ceres_problem.AddResidualBlock(
        residuals::PosePriorError::create(normalised(p.T_W_C), ix.prior_S[i]), nullptr, q_block(k),
        p_block(k));
  }
  // The problem owns the losses only once a residual block holds them.
  if (huber && std::all_of(excluded.begin(), excluded.end(), [](bool e) { return e; })) {
    delete huber;
  }
  if (cauchy && problem.gnss_anchors.empty()) delete cauchy;

  int adjusted_keyframes = 0;
  for (std::size_t k = 0; k < problem.keyframes.size(); ++k) {
    if (!ceres_problem.HasParameterBlock(q_block(k))) continue;
    ceres_problem.SetManifold(q_block(k), quaternion_manifold);
    manifold_used = true;
    if (problem.keyframes[k].fixed) {
      ceres_problem.SetParameterBlockConstant(q_block(k));
      ceres_problem.SetParameterBlockConstant(p_block(k));
    } else {
      ++adjusted_keyframes;
    }
  }
  if (!manifold_used) delete quaternion_manifold;
  for (auto& b : problem.gnss_biases) {
    if (b.fixed && ceres_problem.HasParameterBlock(b.b_W.data())) {
      ceres_problem.SetParameterBlockConstant(b.b_W.data());
    }
  }
  for (auto& pt : problem.points) {
    if (pt.fixed && ceres_problem.HasParameterBlock(pt.p_W.data())) {
      ceres_problem.SetParameterBlockConstant(pt.p_W.data());
    }
  }

  ceres::Solver::Options solver_options;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.num_threads = 1;  // deterministic
  solver_options.linear_solver_type =
      adjusted_keyframes <= options.dense_schur_max_keyframes ||
              !ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)
          ? ceres::DENSE_SCHUR
          : ceres::SPARSE_SCHUR;
  solver_options.logging_type = ceres::SILENT;
  solver_options.minimizer_progress_to_stdout = false;

  auto solve = [&](bool first) {
    if (ceres_problem.NumResidualBlocks() == 0) {
      report.converged = true;
      return;
    }
    ceres::Solver::Summary summary;
    ceres::Solve(solver_options, &ceres_problem, &summary);
    if (first) report.initial_cost = summary.initial_cost;
    report.final_cost = summary.final_cost;
    report.iterations += std::max(0, static_cast<int>(summary.iterations.size()) - 1);
    report.converged = summary.termination_type == ceres::CONVERGENCE;
  };

  auto classify = [&]() {
    report.outlier_observations.clear();
    double inlier_sum = 0, all_sum = 0;
    int inliers = 0, in_front = 0;
    for (std::size_t i = 0; i < problem.observations.size(); ++i) {
      const auto r = reprojection_residual(problem, ix, problem.observations[i]);
      if (!r || excluded[i]) {
        if (r) {
          all_sum += r->squaredNorm();
          ++in_front;
        }
        report.outlier_observations.push_back(static_cast<int>(i));
        continue;
      }
      all_sum += r->squaredNorm();
      ++in_front;
      if (r->norm() > options.outlier_sigmas) {
        report.outlier_observations.push_back(static_cast<int>(i));
      } else {
        inlier_sum += r->squaredNorm();
        ++inliers;
      }
    }
    report.reprojection_rms_sigma = inliers > 0 ? std::sqrt(inlier_sum / (2.0 * inliers)) : 0.0;
    report.reprojection_rms_sigma_all = in_front > 0 ? std::sqrt(all_sum / (2.0 * in_front)) : 0.0;
  };

  solve(true);
  classify();
  if (options.resolve_without_outliers && !report.outlier_observations.empty()) {
    bool removed = false;
    for (const int i : report.outlier_observations) {
      if (observation_block[i]) {
        ceres_problem.RemoveResidualBlock(observation_block[i]);
        observation_block[i] = nullptr;
        excluded[i] = true;  // reported as an outlier whatever its final error
        removed = true;
      }
    }
    if (removed) {
      solve(false);
      classify();
    }
  }
  if (!options.covariance_keyframes.empty())
    compute_covariances(ceres_problem, problem, ix, observation_block, options.covariance_keyframes,
                        report);
  return report;
}

}  // namespace geoposed::slam
