#pragma once
// Relative pose residual: the motion T_Ca_Cb between two cameras as measured (e.g. by the
// fused IMU track) against the estimate T_W_Ca^-1 T_W_Cb, 6-dof, whitened. The error
// follows PoseEstimate's convention applied to T_Ca_Cb (T_true = T_meas "+" [dp, dtheta]):
//
//   T_Ca_Cb = T_W_Ca^-1 T_W_Cb
//   dp     = p_CaCb - p_CaCb_meas                    (in Ca)
//   dtheta = Log(q_CaCb_meas^-1 q_CaCb)              (in Cb)
//   r = S [dp; dtheta],   S^T S = covariance^-1      (6 values)
//
// Parameter blocks (Ceres autodiff): q_WCa [4: x y z w], p_WCa [3], q_WCb [4], p_WCb [3].

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "geoposed/core/pose.hpp"
#include "geoposed/slam/residuals/rotation_log.hpp"

namespace ceres {
class CostFunction;
}

namespace geoposed::slam::residuals {

struct RelativePoseError {
  using Matrix6d = Eigen::Matrix<double, 6, 6>;

  /// sqrt_information_6: S with S^T S = covariance^-1 of [dp, dtheta].
  RelativePoseError(const Pose& T_Ca_Cb_measured, const Matrix6d& sqrt_information_6)
      : T_Ca_Cb(T_Ca_Cb_measured), sqrt_information(sqrt_information_6) {}

  template <typename T>
  bool operator()(const T* q_WCa_xyzw, const T* p_WCa_data, const T* q_WCb_xyzw,
                  const T* p_WCb_data, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q_WCa(q_WCa_xyzw);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> p_WCa(p_WCa_data);
    const Eigen::Map<const Eigen::Quaternion<T>> q_WCb(q_WCb_xyzw);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> p_WCb(p_WCb_data);
    const Eigen::Quaternion<T> q_CaW = q_WCa.conjugate();
    const Eigen::Quaternion<T> q_CaCb = q_CaW * q_WCb;
    const Eigen::Matrix<T, 3, 1> p_CaCb = q_CaW * (p_WCb - p_WCa);
    Eigen::Matrix<T, 6, 1> error;
    error.template head<3>() = p_CaCb - T_Ca_Cb.p.cast<T>();
    error.template tail<3>() =
        rotation_log(Eigen::Quaternion<T>(T_Ca_Cb.q.conjugate().cast<T>() * q_CaCb));
    Eigen::Map<Eigen::Matrix<T, 6, 1>> r(residual);
    r = sqrt_information.cast<T>() * error;
    return true;
  }

  /// The autodiff cost function (6 residuals; blocks 4, 3, 4, 3). The caller owns it.
  static ceres::CostFunction* create(const Pose& T_Ca_Cb_measured,
                                     const Matrix6d& sqrt_information_6);

  Pose T_Ca_Cb;
  Matrix6d sqrt_information;
};

}  // namespace geoposed::slam::residuals
