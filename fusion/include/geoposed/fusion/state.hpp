#pragma once
// The filter state: nominal state, error-state layout and covariance.
//
// Conventions (docs/conventions.md, "Error-state conventions"; docs/fusion.md):
//   error order [dp, dtheta, dv, db_g, db_a], 15 dims;
//   dp = p_true - p_est in W, dv likewise, db = b_true - b_est;
//   orientation error in the body frame: q_WB_true = q_WB_est * Exp(dtheta).
// W is ENU at the session origin, B the IMU frame.
//
// Room for more states: extra error states (camera extrinsics, time offset) are appended
// after kBa; code indexes blocks only through the ErrorIndex constants, never literals.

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
  static constexpr int kCore = 15;  ///< end of the IMU core; extra states would start here
};

/// Dimension of the error state.
inline constexpr int kErrorDim = ErrorIndex::kCore;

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
};

/// Nominal state and the covariance of its error state.
/// Invariant: P is symmetric positive definite.
struct FilterState {
  NominalState x;
  ErrorCovariance P = ErrorCovariance::Identity();
};

/// x <- x (+) dx: p += dp, v += dv, q = q * Exp(dtheta), b += db.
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

}  // namespace geoposed::fusion
