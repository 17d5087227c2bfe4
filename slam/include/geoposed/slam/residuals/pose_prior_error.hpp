#pragma once
// Absolute pose prior residual: T_W_C against a prior, 6-dof, whitened, in PoseEstimate's
// convention (p_true = p + dp in W, q_true = q * Exp(dtheta), dtheta in C):
//
//   dp     = p_WC - p_WC_prior                        (in W)
//   dtheta = Log(q_WC_prior^-1 q_WC)                  (in C)
//   r = S [dp; dtheta],   S^T S = covariance^-1       (6 values)
//
// Parameter blocks (Ceres autodiff): q_WC [4: x y z w], p_WC [3].

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "geoposed/core/pose.hpp"
#include "geoposed/slam/residuals/rotation_log.hpp"

namespace ceres {
class CostFunction;
}

namespace geoposed::slam::residuals {

struct PosePriorError {
  using Matrix6d = Eigen::Matrix<double, 6, 6>;

  /// sqrt_information_6: S with S^T S = covariance^-1 of [dp, dtheta].
  PosePriorError(const Pose& T_W_C_prior, const Matrix6d& sqrt_information_6)
      : T_W_C(T_W_C_prior), sqrt_information(sqrt_information_6) {}

  template <typename T>
  bool operator()(const T* q_WC_xyzw, const T* p_WC_data, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q_WC(q_WC_xyzw);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> p_WC(p_WC_data);
    Eigen::Matrix<T, 6, 1> error;
    error.template head<3>() = p_WC - T_W_C.p.cast<T>();
    error.template tail<3>() =
        rotation_log(Eigen::Quaternion<T>(T_W_C.q.conjugate().cast<T>() * q_WC));
    Eigen::Map<Eigen::Matrix<T, 6, 1>> r(residual);
    r = sqrt_information.cast<T>() * error;
    return true;
  }

  /// The autodiff cost function (6 residuals; blocks 4, 3). The caller owns it.
  static ceres::CostFunction* create(const Pose& T_W_C_prior, const Matrix6d& sqrt_information_6);

  Pose T_W_C;
  Matrix6d sqrt_information;
};

}  // namespace geoposed::slam::residuals
