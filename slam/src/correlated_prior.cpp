#include "geoposed/slam/correlated_prior.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace geoposed::slam {

double correlation_factor(double tau_s, double dt_s) {
  if (!(dt_s > 0)) throw std::invalid_argument("correlation_factor: dt must be > 0");
  if (!(tau_s > 0)) return 1.0;
  return std::max(1.0, tau_s / dt_s);
}

Eigen::Matrix<double, 6, 6> deweighted_prior_covariance(const Eigen::Matrix<double, 6, 6>& cov,
                                                        const Eigen::Quaterniond& q_WC,
                                                        const PriorDeweighting& f) {
  if (!(f.position >= 1.0) || !(f.tilt >= 1.0) || !(f.yaw >= 1.0))
    throw std::invalid_argument("deweighted_prior_covariance: factors must be >= 1");
  if (f.position == 1.0 && f.tilt == 1.0 && f.yaw == 1.0) return cov;  // bit for bit
  const Eigen::Matrix3d R_WC = q_WC.normalized().toRotationMatrix();
  const Eigen::Vector3d d(std::sqrt(f.tilt), std::sqrt(f.tilt), std::sqrt(f.yaw));
  Eigen::Matrix<double, 6, 6> T = Eigen::Matrix<double, 6, 6>::Zero();
  T.topLeftCorner<3, 3>() = std::sqrt(f.position) * Eigen::Matrix3d::Identity();
  T.bottomRightCorner<3, 3>() = R_WC.transpose() * d.asDiagonal() * R_WC;
  Eigen::Matrix<double, 6, 6> out = T * cov * T.transpose();
  return 0.5 * (out + out.transpose());
}

}  // namespace geoposed::slam
