#pragma once
// GNSS anchor residual with a receiver bias: the antenna of a camera at T_W_C, at
// p_C_antenna in C, plus the fix's slowly wandering error b_W (the keyframe's GNSS bias,
// a Gauss-Markov state: gnss_bias_gauss_markov_error.hpp), against the fix p_W_antenna,
// whitened by the covariance of the fix's *white* part only (the correlated part is b_W):
//
//   e = p_WC + R_WC p_C_antenna + b_W - p_W_antenna,   r = S e,   S^T S = cov_white_W^-1
//
// Parameter blocks (Ceres autodiff): q_WC [4: x y z w], p_WC [3], b_W [3].

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace ceres {
class CostFunction;
}

namespace geoposed::slam::residuals {

struct GnssBiasedAnchorError {
  /// sqrt_information_W: S with S^T S = cov_white_W^-1 (whitening.hpp's sqrt_information()).
  GnssBiasedAnchorError(const Eigen::Vector3d& p_W_antenna_measured,
                        const Eigen::Vector3d& p_C_antenna_lever,
                        const Eigen::Matrix3d& sqrt_information_W)
      : p_W_antenna(p_W_antenna_measured),
        p_C_antenna(p_C_antenna_lever),
        sqrt_information(sqrt_information_W) {}

  template <typename T>
  bool operator()(const T* q_WC_xyzw, const T* p_WC_data, const T* b_W_data, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q_WC(q_WC_xyzw);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> p_WC(p_WC_data);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> b_W(b_W_data);
    const Eigen::Matrix<T, 3, 1> error =
        p_WC + q_WC * p_C_antenna.cast<T>() + b_W - p_W_antenna.cast<T>();
    Eigen::Map<Eigen::Matrix<T, 3, 1>> r(residual);
    r = sqrt_information.cast<T>() * error;
    return true;
  }

  /// The autodiff cost function (3 residuals; blocks 4, 3, 3). The caller owns it.
  static ceres::CostFunction* create(const Eigen::Vector3d& p_W_antenna_measured,
                                     const Eigen::Vector3d& p_C_antenna_lever,
                                     const Eigen::Matrix3d& sqrt_information_W);

  Eigen::Vector3d p_W_antenna;
  Eigen::Vector3d p_C_antenna;
  Eigen::Matrix3d sqrt_information;
};

}  // namespace geoposed::slam::residuals
