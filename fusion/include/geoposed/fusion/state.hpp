#pragma once
// The filter state: nominal state, error-state layout and covariance.
//
// Conventions (docs/conventions.md, "Error-state conventions"; docs/fusion.md):
//   error order [dp, dtheta, dv, db_g, db_a | dc_U], 15 + 1 dims;
//   dp = p_true - p_est in W, dv likewise, db = b_true - b_est;
//   dc_U = c_true - c_est: the GNSS receiver's vertical error (a Gauss-Markov state).
//   orientation error in the body frame: q_WB_true = q_WB_est * Exp(dtheta).
// W is ENU at the session origin, B the IMU frame.
//
// Extra states are appended after the IMU core (kCore); code indexes blocks only through
// the ErrorIndex constants, never literals. The first extra state is the GNSS vertical
// error c_U (docs/fusion.md, "Vertical channel"); files and NEES that describe the IMU
// core (filter_cov.csv, bench's 15-dof NEES) use the first kCore dims.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "geoposed/core/time.hpp"

namespace geoposed::fusion {

/// Offsets of the 3-vector blocks of the error state.
struct ErrorIndex {
  static constexpr int kP = 0;      ///< position error dp (W)
  static constexpr int kTheta = 3;  ///< orientation error dtheta (B)
  static constexpr int kV = 6;      ///< velocity error dv (W)
  static constexpr int kBg = 9;     ///< gyroscope bias error
  static constexpr int kBa = 12;    ///< accelerometer bias error
  static constexpr int kCore = 15;  ///< end of the IMU core; extra states start here
  static constexpr int kGnssBiasU = 15;  ///< GNSS vertical error c_U [m] (1 dim)
  static constexpr int kEnd = 16;        ///< end of the error state
};

/// Dimension of the error state.
inline constexpr int kErrorDim = ErrorIndex::kEnd;
/// Dimension of the IMU core [dp, dtheta, dv, db_g, db_a] (what the replay files hold).
inline constexpr int kCoreDim = ErrorIndex::kCore;

using ErrorVector = Eigen::Matrix<double, kErrorDim, 1>;
using ErrorCovariance = Eigen::Matrix<double, kErrorDim, kErrorDim>;

/// The nominal (estimated) state of B in W at time t_ns.
/// Invariant: q_WB is unit norm.
struct NominalState {
  TimestampNs t_ns = 0;
  Eigen::Vector3d p_WB = Eigen::Vector3d::Zero();  ///< position of B in W [m]
  Eigen::Vector3d v_WB = Eigen::Vector3d::Zero();  ///< velocity of B in W [m/s]
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();
  Eigen::Vector3d b_g = Eigen::Vector3d::Zero();  ///< gyroscope bias [rad/s]
  Eigen::Vector3d b_a = Eigen::Vector3d::Zero();  ///< accelerometer bias [m/s^2]
  /// The GNSS receiver's current vertical position error [m] (reported height = true
  /// antenna height + c_gnss_U + white noise): a first-order Gauss-Markov process.
  double c_gnss_U = 0.0;
};

/// Nominal state and the covariance of its error state.
/// Invariant: P is symmetric positive definite.
struct FilterState {
  NominalState x;
  ErrorCovariance P = ErrorCovariance::Identity();
};

/// x <- x (+) dx: p += dp, v += dv, q = q * Exp(dtheta), b += db, c_U += dc_U.
void inject_error(NominalState& x, const ErrorVector& dx);

/// The error that takes `estimate` to `truth` (truth = estimate (+) error), in the
/// conventions above; what NEES is computed from.
ErrorVector state_error(const NominalState& truth, const NominalState& estimate);

/// Covariance of the error after injecting dtheta into q (error reset): P <- G P G^T
/// with G = I except G_theta = I - [dtheta / 2]x (Sola 2017, eq. 287, local error).
void reset_covariance(ErrorCovariance& P, const Eigen::Vector3d& dtheta);

/// P <- (P + P^T) / 2.
inline void symmetrize(ErrorCovariance& P) { P = (0.5 * (P + P.transpose())).eval(); }

/// The world-frame covariance diag(s_roll^2, s_pitch^2, s_yaw^2) of a rotation error
/// about the W axes, expressed for the body-frame error of q_WB: R^T Sigma_W R.
Eigen::Matrix3d body_orientation_covariance(const Eigen::Quaterniond& q_WB,
                                            const Eigen::Matrix3d& sigma_W);

/// ZYX yaw of q_WB (about W up, counter-clockwise from East) [rad].
double yaw_of(const Eigen::Quaterniond& q_WB);

/// Variance of the filter's yaw: its body-frame orientation error along world up [rad^2].
double yaw_variance(const FilterState& st);

/// Variance of the filter's tilt: the orientation error normal to world up, summed over
/// its two axes (the orientation block's trace minus yaw_variance) [rad^2]. Not clamped:
/// rounding can make it slightly negative.
double tilt_variance(const FilterState& st);

}  // namespace geoposed::fusion
