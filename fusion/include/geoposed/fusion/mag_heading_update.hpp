#pragma once
// Magnetometer heading update: only the azimuth of the horizontal field is used, and
// (by default) only the yaw is corrected by it.
//
// World field model: the horizontal component of the field points to magnetic north,
// which lies `declination` east of true north. With m_W = R(q_WB) m_B and
// az(m) = atan2(m_E, m_N) (clockwise from true north):
//   z = declination,  h(x) = az(R m_B),  r = wrap(declination - az(R m_B))
//   H_theta = -J_az R [m_B]x,  J_az = [m_N, -m_E, 0] / (m_E^2 + m_N^2)
// The tilt compensation is the current roll/pitch inside R; H_theta is the exact
// derivative. Noise: sensor noise sigma_m per axis through J_az, plus a heading term:
//   R = sigma_m^2 |J_az|^2 + sigma_heading^2.
// Yaw-only correction (mag_gain_projection): the gain is projected so that the update
// changes the orientation only about world up and leaves the accelerometer bias alone;
// the Joseph form keeps the covariance exact for that gain. Without it the magnetometer
// steers roll/pitch along the direction gravity cannot see at rest (tilt vs. b_a).

#include <optional>

#include "geoposed/core/time.hpp"
#include "geoposed/fusion/ekf_update.hpp"

namespace geoposed::fusion {

struct MagHeadingMeasurement {
  TimestampNs t_ns = 0;
  Eigen::Vector3d m_B = Eigen::Vector3d::Zero();  ///< [uT]
  double declination_rad = 0.0;                   ///< east positive
};

struct MagHeadingNoise {
  double sigma_field_uT = 0.5;       ///< per-axis sensor noise
  /// Extra heading noise (residual hard/soft iron, local fields). These errors are
  /// correlated over seconds, so the estimator also limits the rate (MagTuning).
  double sigma_heading_rad = 0.087;  // ~5 deg
  double min_horizontal_uT = 2.0;    ///< below this the heading is undefined
};

/// az(R m_B): the azimuth of the horizontal measured field in W [rad].
double magnetic_azimuth(const NominalState& x, const Eigen::Vector3d& m_B);

/// Empty when the horizontal field is too weak to define a heading.
std::optional<Linearization<1>> linearize_mag_heading(const NominalState& x,
                                                      const MagHeadingMeasurement& z,
                                                      const MagHeadingNoise& noise);

/// The gain projection of the yaw-only update: identity, except the orientation block
/// u u^T (u = R^T e_z, world up in B) and a zero accelerometer-bias block.
ErrorCovariance mag_gain_projection(const NominalState& x);

}  // namespace geoposed::fusion
