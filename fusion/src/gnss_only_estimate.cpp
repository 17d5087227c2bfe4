#include "geoposed/fusion/gnss_only_estimate.hpp"

#include <algorithm>

namespace geoposed::fusion {

PoseEstimate gnss_only_estimate(const GnssMeasurement& m, const Eigen::Vector3d& p_BA) {
  PoseEstimate e;
  e.t_ns = m.t_ns;
  e.frame = PoseFrame::kBody;
  e.source = PoseSource::kFilter;
  e.initialised = false;
  e.orientation_valid = false;
  e.p_WX = m.position.p_WA;
  Eigen::Matrix3d cov_p = m.position.cov_W;
  if (m.position.horizontal_only) cov_p(2, 2) = std::max(cov_p(2, 2), 100.0);
  cov_p += Eigen::Matrix3d::Identity() * p_BA.squaredNorm();
  Eigen::Matrix<double, 6, 6> C = Eigen::Matrix<double, 6, 6>::Zero();
  C.topLeftCorner<3, 3>() = cov_p;
  e.covariance = C;
  if (m.velocity) {
    Eigen::Vector3d v = m.velocity->v_WA;
    Eigen::Matrix3d cov_v = m.velocity->cov_W;
    if (m.velocity->horizontal_only) {
      v.z() = 0.0;
      cov_v.row(2).setZero();
      cov_v.col(2).setZero();
      cov_v(2, 2) = 0.5 * 0.5;
    }
    e.v_WX = v;
    e.v_covariance = cov_v;
  }
  return e;
}

}  // namespace geoposed::fusion
