#pragma once
// De-weighting the filter's absolute pose priors for their time correlation.
//
// Each keyframe's pose prior is the filter's camera pose at its time, with the filter's
// covariance. The filter's errors wander slowly (its position is made of the same GNSS
// fixes the anchors are; its yaw drifts with the gyro bias and the magnetometer's error),
// so the priors of keyframes a second apart repeat the same error; taken as independent,
// N of them claim sqrt(N) times the confidence the filter has, and they outweigh the
// anchors. As the filter does with its GNSS fixes, a prior that follows another after dt
// is counted as dt / tau of an independent look: its covariance times
// correlation_factor(tau, dt) = max(1, tau / dt), about one prior's worth per
// correlation time tau.
//
// Position, tilt and yaw get their own factors because what else constrains them
// differs: the anchors over a walked track fix the map's yaw, nothing but the priors
// (the filter's gravity) fixes its tilt. Tilt and yaw are split in W (the z component of
// the rotation error in W is yaw), the prior's orientation error is in C.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace geoposed::slam {

/// max(1, tau_s / dt_s); 1 for tau_s <= 0 (no de-weighting). dt_s > 0.
double correlation_factor(double tau_s, double dt_s);

/// Variance factors of a pose prior: position, tilt (W's x and y rotation), yaw (W's z).
struct PriorDeweighting {
  double position = 1.0;
  double tilt = 1.0;
  double yaw = 1.0;
};

/// The covariance of [dp (W), dtheta (C)] with the position variance times f.position,
/// the orientation's tilt and yaw variances (in W, through q_WC) times f.tilt and f.yaw:
/// T cov T^T, T = diag(sqrt(f.position) I, R_CW diag(sqrt(f.tilt), sqrt(f.tilt),
/// sqrt(f.yaw)) R_WC), so it stays symmetric positive definite. Factors must be >= 1.
Eigen::Matrix<double, 6, 6> deweighted_prior_covariance(const Eigen::Matrix<double, 6, 6>& cov,
                                                        const Eigen::Quaterniond& q_WC,
                                                        const PriorDeweighting& f);

}  // namespace geoposed::slam
