#pragma once
// GNSS anchor residual: the antenna of a camera at T_W_C, at p_C_antenna in C, against a
// fix p_W_antenna with covariance cov_W, whitened:
//
//   e = p_WC + R_WC p_C_antenna - p_W_antenna,   r = S e,   S^T S = cov_W^-1   (3 values)
//
// Parameter blocks (Ceres autodiff): q_WC [4: x y z w], p_WC [3].

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace ceres {
class CostFunction;
}

namespace geoposed::slam::residuals {

struct GnssAnchorError {
  /// sqrt_information_W: S with S^T S = cov_W^-1 (whitening.hpp's sqrt_information()).
  GnssAnchorError(const Eigen::Vector3d& p_W_antenna_measured,
                  const Eigen::Vector3d& p_C_antenna_lever,
                  const Eigen::Matrix3d& sqrt_information_W)
      : p_W_antenna(p_W_antenna_measured),
        p_C_antenna(p_C_antenna_lever),
        sqrt_information(sqrt_information_W) {}

  template <typename T>
  bool operator()(const T* q_WC_xyzw, const T* p_WC_data, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q_WC(q_WC_xyzw);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> p_WC(p_WC_data);
    const Eigen::Matrix<T, 3, 1> error =
        p_WC + q_WC * p_C_antenna.cast<T>() - p_W_antenna.cast<T>();
    Eigen::Map<Eigen::Matrix<T, 3, 1>> r(residual);
    r = sqrt_information.cast<T>() * error;
    return true;
  }

  /// The autodiff cost function (3 residuals; blocks 4, 3). The caller owns it.
  static ceres::CostFunction* create(const Eigen::Vector3d& p_W_antenna_measured,
                                     const Eigen::Vector3d& p_C_antenna_lever,
                                     const Eigen::Matrix3d& sqrt_information_W);

  Eigen::Vector3d p_W_antenna;
  Eigen::Vector3d p_C_antenna;
  Eigen::Matrix3d sqrt_information;
};

}  // namespace geoposed::slam::residuals
