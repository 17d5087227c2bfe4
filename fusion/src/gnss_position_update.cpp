#include "geoposed/fusion/gnss_position_update.hpp"

#include "geoposed/fusion/so3.hpp"

namespace geoposed::fusion {

Eigen::Vector3d predict_antenna_position(const NominalState& x, const Eigen::Vector3d& p_BA) {
  return x.p_WB + x.q_WB * p_BA;
}

Linearization<3> linearize_gnss_position(const NominalState& x, const Eigen::Vector3d& p_BA,
                                         const GnssPositionMeasurement& z) {
  Linearization<3> lin;
  const Eigen::Matrix3d R = x.q_WB.toRotationMatrix();
  lin.r = z.p_WA - (x.p_WB + R * p_BA);
  lin.H.block<3, 3>(0, ErrorIndex::kP).setIdentity();
  lin.H.block<3, 3>(0, ErrorIndex::kTheta) = -R * skew(p_BA);
  lin.R = z.cov_W;
  return lin;
}

Linearization<2> linearize_gnss_position_horizontal(const NominalState& x,
                                                    const Eigen::Vector3d& p_BA,
                                                    const GnssPositionMeasurement& z) {
  const Linearization<3> full = linearize_gnss_position(x, p_BA, z);
  Linearization<2> lin;
  lin.r = full.r.head<2>();
  lin.H = full.H.topRows<2>();
  lin.R = full.R.topLeftCorner<2, 2>();
  return lin;
}

}  // namespace geoposed::fusion
