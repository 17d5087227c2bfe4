#pragma once
// Between-factor of a first-order Gauss-Markov GNSS bias (the receiver's correlated
// error, correlation time tau, stationary covariance Sigma_b) from keyframe a to a later
// keyframe b, dt apart:
//
//   phi = exp(-dt / tau)
//   e = b_b - phi b_a,   cov(e) = (1 - phi^2) Sigma_b,   r = S e,   S^T S = cov(e)^-1
//
// (the exact discretisation: b_b = phi b_a + w, w ~ N(0, (1 - phi^2) Sigma_b)).
// Parameter blocks (Ceres autodiff): b_a [3], b_b [3].

#include <Eigen/Core>

namespace ceres {
class CostFunction;
}

namespace geoposed::slam::residuals {

struct GnssBiasGaussMarkovError {
  /// phi = exp(-dt/tau); sqrt_information: S with S^T S = ((1 - phi^2) Sigma_b)^-1.
  GnssBiasGaussMarkovError(double phi_ab, const Eigen::Matrix3d& sqrt_information_3)
      : phi(phi_ab), sqrt_information(sqrt_information_3) {}

  template <typename T>
  bool operator()(const T* b_a_data, const T* b_b_data, T* residual) const {
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> b_a(b_a_data);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> b_b(b_b_data);
    const Eigen::Matrix<T, 3, 1> error = b_b - T(phi) * b_a;
    Eigen::Map<Eigen::Matrix<T, 3, 1>> r(residual);
    r = sqrt_information.cast<T>() * error;
    return true;
  }

  /// The autodiff cost function (3 residuals; blocks 3, 3). The caller owns it.
  static ceres::CostFunction* create(double phi_ab, const Eigen::Matrix3d& sqrt_information_3);

  double phi;
  Eigen::Matrix3d sqrt_information;
};

}  // namespace geoposed::slam::residuals
