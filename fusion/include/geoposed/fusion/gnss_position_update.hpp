#pragma once
// GNSS position update: the antenna position in W, with the lever arm p_BA.
//
//   h(x) = p_WB + R(q_WB) p_BA
//   H_p = I,  H_theta = -R [p_BA]x   (body-frame orientation error)
// A 2D fix (stale height) measures only East and North (the first two rows).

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

}  // namespace geoposed::fusion
