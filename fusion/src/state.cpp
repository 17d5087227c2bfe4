#include "geoposed/fusion/state.hpp"

#include <cmath>

#include "geoposed/fusion/so3.hpp"

namespace geoposed::fusion {

void inject_error(NominalState& x, const ErrorVector& dx) {
  x.p_WB += dx.segment<3>(ErrorIndex::kP);
  x.v_WB += dx.segment<3>(ErrorIndex::kV);
  x.q_WB = (x.q_WB * quat_exp(dx.segment<3>(ErrorIndex::kTheta))).normalized();
  x.b_g += dx.segment<3>(ErrorIndex::kBg);
  x.b_a += dx.segment<3>(ErrorIndex::kBa);
  x.c_gnss_U += dx(ErrorIndex::kGnssBiasU);
}

ErrorVector state_error(const NominalState& truth, const NominalState& estimate) {
  ErrorVector e;
  e.segment<3>(ErrorIndex::kP) = truth.p_WB - estimate.p_WB;
  e.segment<3>(ErrorIndex::kV) = truth.v_WB - estimate.v_WB;
  e.segment<3>(ErrorIndex::kTheta) = quat_log(estimate.q_WB.conjugate() * truth.q_WB);
  e.segment<3>(ErrorIndex::kBg) = truth.b_g - estimate.b_g;
  e.segment<3>(ErrorIndex::kBa) = truth.b_a - estimate.b_a;
  e(ErrorIndex::kGnssBiasU) = truth.c_gnss_U - estimate.c_gnss_U;
  return e;
}

void reset_covariance(ErrorCovariance& P, const Eigen::Vector3d& dtheta) {
  // G = I except the theta block; P <- G P G^T touches only theta rows and columns.
  const Eigen::Matrix3d G = Eigen::Matrix3d::Identity() - skew(0.5 * dtheta);
  constexpr int t = ErrorIndex::kTheta;
  const Eigen::Matrix<double, 3, kErrorDim> rows = G * P.middleRows<3>(t);
  P.middleRows<3>(t) = rows;
  const Eigen::Matrix<double, kErrorDim, 3> cols = P.middleCols<3>(t) * G.transpose();
  P.middleCols<3>(t) = cols;
  symmetrize(P);
}

Eigen::Matrix3d body_orientation_covariance(const Eigen::Quaterniond& q_WB,
                                            const Eigen::Matrix3d& sigma_W) {
  // q_true = Exp_W(e_W) q = q Exp(R^T e_W): e_B = R^T e_W.
  const Eigen::Matrix3d R = q_WB.toRotationMatrix();
  return R.transpose() * sigma_W * R;
}

double yaw_of(const Eigen::Quaterniond& q_WB) {
  const Eigen::Matrix3d R = q_WB.toRotationMatrix();
  return std::atan2(R(1, 0), R(0, 0));
}

double yaw_variance(const FilterState& st) {
  const Eigen::Vector3d u = st.x.q_WB.conjugate() * Eigen::Vector3d::UnitZ();
  return u.dot(st.P.block<3, 3>(ErrorIndex::kTheta, ErrorIndex::kTheta) * u);
}

double tilt_variance(const FilterState& st) {
  return st.P.block<3, 3>(ErrorIndex::kTheta, ErrorIndex::kTheta).trace() - yaw_variance(st);
}

}  // namespace geoposed::fusion
