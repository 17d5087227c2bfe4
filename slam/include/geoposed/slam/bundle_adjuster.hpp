#pragma once
// Bundle adjustment in Ceres: camera poses T_W_C and points p_W in the world frame W
// (ENU at the origin, metres), refined against image observations and the metric,
// geo-registered anchors that make the map's scale and placement GNSS's: antenna
// positions from GNSS fixes, relative-motion priors between keyframes from the fused
// IMU track, and absolute pose priors. Each residual is one type in its own file under
// geoposed/slam/residuals/ (with its Jacobian tested against finite differences).
//
// A plain function over a plain problem: no threads, no I/O; one Ceres thread, so the
// same problem gives the same result. Poses are parameterised as (q_WC, p_WC) with
// Ceres' quaternion manifold; fixed keyframes and fixed points are held constant (gauge
// and sliding-window boundary).

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "geoposed/core/pose.hpp"

namespace geoposed::slam {

/// A camera pose to adjust (a keyframe).
struct BaKeyframe {
  std::uint64_t id = 0;
  Pose T_W_C;
  bool fixed = false;
};

/// A point to adjust.
struct BaPoint {
  std::uint64_t id = 0;
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  bool fixed = false;
};

/// Keyframe `keyframe_id` sees point `point_id` at undistorted normalised image-plane
/// coordinates `xy` (x/z, y/z in C), with standard deviation `sigma` in those units
/// (pixels / focal length).
struct BaObservation {
  std::uint64_t keyframe_id = 0;
  std::uint64_t point_id = 0;
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();
  double sigma = 1.0 / 500.0;
};

/// A GNSS fix as an anchor of keyframe `keyframe_id`: the antenna, at `p_C_antenna` in
/// the camera frame (the lever arm p_imu_antenna carried through T_C_B), was at
/// `p_W_antenna` with covariance `cov_W`. Robust loss.
/// Without `bias_id` the fix's error is taken as independent of every other fix's and
/// `cov_W` is its whole covariance (from GST or DOPs). With `bias_id` the fix is
/// `p_W_antenna = antenna + b + white noise`, b the GNSS bias `bias_id` (BaGnssBias), and
/// `cov_W` is the covariance of the white part only.
struct BaGnssAnchor {
  std::uint64_t keyframe_id = 0;
  Eigen::Vector3d p_W_antenna = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_C_antenna = Eigen::Vector3d::Zero();
  Eigen::Matrix3d cov_W = Eigen::Matrix3d::Identity();
  std::optional<std::uint64_t> bias_id;
};

/// A GNSS bias state to adjust: the receiver's time-correlated error b_W (W, metres) at
/// one fix (VisualSlam: one per anchored keyframe, with the keyframe's id). Fixed: the
/// sliding window's boundary (an older keyframe's bias, held as its poses are).
struct BaGnssBias {
  std::uint64_t id = 0;
  Eigen::Vector3d b_W = Eigen::Vector3d::Zero();
  bool fixed = false;
};

/// First-order Gauss-Markov link between two biases: b_b = phi b_a + w, phi =
/// exp(-dt/tau), w ~ N(0, covariance) with covariance = (1 - phi^2) Sigma_b (Sigma_b the
/// stationary bias covariance). gnss_bias_gauss_markov_error.hpp.
struct BaGnssBiasLink {
  std::uint64_t bias_a = 0;
  std::uint64_t bias_b = 0;
  double phi = 1.0;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();
};

/// Prior b_W ~ N(b_prior_W, covariance) on one bias: the first of a chain (mean 0,
/// Sigma_b). It fixes the direction in which the map and every bias move together.
struct BaGnssBiasPrior {
  std::uint64_t bias_id = 0;
  Eigen::Vector3d b_prior_W = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();
};

/// The motion between two keyframes as the fused IMU track saw it: T_Ca_Cb, with the
/// covariance of [dp (in Ca), dtheta (in Cb)] where T_true = T_meas * Exp([dp, dtheta]).
struct BaRelativePose {
  std::uint64_t keyframe_a = 0;
  std::uint64_t keyframe_b = 0;
  Pose T_Ca_Cb;
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Identity();
};

/// An absolute prior on one keyframe's pose T_W_C, covariance of [dp (in W), dtheta (in C)]
/// (PoseEstimate's convention: q_true = q * Exp(dtheta), p_true = p + dp).
struct BaPosePrior {
  std::uint64_t keyframe_id = 0;
  Pose T_W_C;
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Identity();
};

struct BaProblem {
  std::vector<BaKeyframe> keyframes;
  std::vector<BaPoint> points;
  std::vector<BaObservation> observations;
  std::vector<BaGnssAnchor> gnss_anchors;
  std::vector<BaRelativePose> relative_poses;
  std::vector<BaPosePrior> pose_priors;
  std::vector<BaGnssBias> gnss_biases;
  std::vector<BaGnssBiasLink> gnss_bias_links;
  std::vector<BaGnssBiasPrior> gnss_bias_priors;
};

struct BaOptions {
  int max_iterations = 10;
  /// Huber loss on reprojection residuals, in standard deviations.
  double reprojection_huber = 2.0;
  /// Robust loss on GNSS anchors, in standard deviations (Cauchy: multipath).
  double gnss_cauchy = 3.0;
  /// After solving: observations whose error exceeds this many sigmas are reported.
  double outlier_sigmas = 3.0;
  /// When the first solve leaves outliers, solve once more without them (their Huber
  /// pull gone); they are still reported. Costs one more (warm-started) solve.
  bool resolve_without_outliers = true;
  /// Linear solver: DENSE_SCHUR up to this many adjusted keyframes, SPARSE_SCHUR above.
  int dense_schur_max_keyframes = 40;
  /// Keyframes whose pose covariance is computed after the last solve (Ceres'
  /// `Covariance`, SPARSE_QR on the final problem's Jacobian, robust losses applied);
  /// empty: none. Points seen from less than 0.5 deg of parallax (one observation left,
  /// a camera standing still) are held at their estimate for it: their depth would be
  /// unobservable. Points fixed for the covariance add no uncertainty of their own.
  std::vector<std::uint64_t> covariance_keyframes = {};
};

/// Costs are Ceres' (0.5 * sum of robustified squared residuals, all residual types).
struct BaReport {
  bool converged = false;   ///< the last solve met a Ceres convergence tolerance
  int iterations = 0;       ///< over all solves
  double initial_cost = 0;  ///< before the first solve, every residual
  double final_cost = 0;    ///< after the last solve, without the observations it dropped
  /// RMS reprojection error after, in sigmas per image axis (sqrt(sum |r|^2 / 2n)), over
  /// the observations not reported as outliers; _all over every observation in front of
  /// its camera.
  double reprojection_rms_sigma = 0;
  double reprojection_rms_sigma_all = 0;
  /// Indices into problem.observations (ascending) whose error |r| after solving exceeds
  /// outlier_sigmas, whose point is not in front of its camera (before or after), or
  /// that the second solve (resolve_without_outliers) left out.
  std::vector<int> outlier_observations;
  /// For each id of BaOptions::covariance_keyframes that was adjusted (not fixed, touched
  /// by a residual), in that order: the covariance of [dp (W), dtheta (C)] of its pose,
  /// PoseEstimate's convention (q_true = q Exp(dtheta), p_true = p + dp). Empty, with
  /// `covariance_error` saying why, when Ceres could not compute it (a rank-deficient
  /// Jacobian: a gauge the residuals leave free).
  std::vector<std::pair<std::uint64_t, Eigen::Matrix<double, 6, 6>>> keyframe_covariances;
  std::string covariance_error;
};

/// Adjusts the non-fixed keyframes and points of `problem` in place (quaternions are
/// normalised on the way). Keyframes and points no residual touches are left as they
/// are; so are biases. The gauge is the caller's: fix keyframes, or give GNSS anchors /
/// pose priors. With biased anchors the map's translation and the biases are observable
/// only together (their sum): a bias prior, a fixed bias or a position prior must fix it.
/// Throws std::invalid_argument naming the item (e.g. "observations[3]") when an
/// observation or prior names an unknown keyframe/point, an id is repeated, a value is
/// not finite, a sigma is not positive or a covariance is not symmetric positive
/// definite, a bias link's phi is not in (0, 1], or an option is out of range;
/// `problem` is then unchanged.
BaReport bundle_adjust(BaProblem& problem, const BaOptions& options = {});

}  // namespace geoposed::slam
