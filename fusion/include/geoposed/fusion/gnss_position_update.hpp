#pragma once
// GNSS position update: the antenna position in W, with the lever arm p_BA.
//
//   h(x) = p_WB + R(q_WB) p_BA + c_U e_U
//   H_p = I,  H_theta = -R [p_BA]x   (body-frame orientation error),  H_cU = e_U
// c_U is the receiver's vertical error state (NominalState::c_gnss_U), along W's up
// (the fix's local up differs from it by the angle subtended from the origin: 0.01 deg
// per km). A 2D fix (stale height) measures only East and North (the first two rows).

#include <optional>

#include "geoposed/core/time.hpp"
#include "geoposed/fusion/ekf_update.hpp"

namespace geoposed::fusion {

/// A GNSS antenna position, already in W, with its covariance in W.
struct GnssPositionMeasurement {
  TimestampNs t_ns = 0;
  Eigen::Vector3d p_WA = Eigen::Vector3d::Zero();
  Eigen::Matrix3d cov_W = Eigen::Matrix3d::Identity();  ///< [m^2]
  bool horizontal_only = false;                         ///< 2D fix: E, N only
};

/// The predicted antenna position p_WB + R p_BA.
Eigen::Vector3d predict_antenna_position(const NominalState& x, const Eigen::Vector3d& p_BA);

/// 3D position measurement.
Linearization<3> linearize_gnss_position(const NominalState& x, const Eigen::Vector3d& p_BA,
                                         const GnssPositionMeasurement& z);
/// East/North only (for 2D fixes).
Linearization<2> linearize_gnss_position_horizontal(const NominalState& x,
                                                    const Eigen::Vector3d& p_BA,
                                                    const GnssPositionMeasurement& z);

/// How a fix's reported covariance is split between the receiver's slowly varying error
/// and white noise (docs/fusion.md, "Vertical channel").
///  - Horizontal: no states; the horizontal block is scaled by max(1, tau_h / dt), dt
///    the time since the previous fix (de-weighting for the correlation).
///  - Vertical: a share `bias_fraction^2` of the reported vertical variance is the
///    Gauss-Markov state c_U (correlation time tau_v, stationary sigma
///    bias_fraction * sigma_v); the rest, (1 - bias_fraction^2) sigma_v^2, is the
///    measurement noise, de-weighted like the horizontal by max(1, tau_h / dt): it is not
///    white either (multipath from reflected satellites comes and goes over seconds to
///    tens of seconds); counted as white it let one multipath jump set the vertical
///    velocity and accelerometer bias. bias_fraction = 0: no state, and the whole
///    vertical is de-weighted (the model before the state existed).
struct GnssErrorSplit {
  double horizontal_correlation_s = 40.0;  ///< tau_h; 0: fixes independent
  double vertical_bias_fraction = 0.8;
  double vertical_bias_tau_s = 60.0;
};

/// The measurement with its covariance reduced to the part not in c_U (split above); dt_s
/// since the previous fix, empty for the first.
GnssPositionMeasurement white_part(const GnssPositionMeasurement& z, std::optional<double> dt_s,
                                   const GnssErrorSplit& split);

/// The stationary sigma of c_U for this fix's reported vertical variance.
double vertical_bias_sigma(const GnssPositionMeasurement& z, const GnssErrorSplit& split);

/// Advances c_U over dt_s as a first-order Gauss-Markov process with stationary sigma
/// `sigma_m`: c <- phi c, P's c row and column x phi, P_cc += sigma^2 (1 - phi^2),
/// phi = exp(-dt / tau). Without dt (the first fix) c is set to 0 with variance sigma^2,
/// uncorrelated with the rest.
void propagate_vertical_bias(FilterState& st, std::optional<double> dt_s, double sigma_m,
                             double tau_s);

/// For a state whose position was initialised from the 3D fix `z` (p_WB = z.p_WA - R p_BA):
/// c_U = 0 with variance sigma_m^2 and, since that fix's height carried the receiver's
/// error, dp_U = -(c_U + white): the cross-covariance P(dp_U, dc_U) = -sigma_m^2 (the
/// initial height and c_U are not independent; without it the next fix, which carries
/// nearly the same c_U, would count as new information on the height).
void seed_vertical_bias(FilterState& st, double sigma_m);

}  // namespace geoposed::fusion
