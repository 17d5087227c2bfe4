#pragma once
// Prior on a GNSS bias (the first of a map's Gauss-Markov chain, or the boundary of the
// sliding window): b_W against b_prior with covariance Sigma (the receiver's stationary
// bias covariance for the first bias), whitened:
//
//   e = b_W - b_prior,   r = S e,   S^T S = Sigma^-1   (3 values)
//
// With the map's translation and every bias moving together (the fixes see only their
// sum), this prior is what fixes that direction (bundle_adjuster.hpp, "gauge").
// Parameter block (Ceres autodiff): b_W [3].

#include <Eigen/Core>

namespace ceres {
class CostFunction;
}

namespace geoposed::slam::residuals {

struct GnssBiasPriorError {
  GnssBiasPriorError(const Eigen::Vector3d& b_prior_W, const Eigen::Matrix3d& sqrt_information_3)
      : b_prior(b_prior_W), sqrt_information(sqrt_information_3) {}

  template <typename T>
  bool operator()(const T* b_W_data, T* residual) const {
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> b_W(b_W_data);
    Eigen::Map<Eigen::Matrix<T, 3, 1>> r(residual);
    r = sqrt_information.cast<T>() * (b_W - b_prior.cast<T>());
    return true;
  }

  /// The autodiff cost function (3 residuals; block 3). The caller owns it.
  static ceres::CostFunction* create(const Eigen::Vector3d& b_prior_W,
                                     const Eigen::Matrix3d& sqrt_information_3);

  Eigen::Vector3d b_prior;
  Eigen::Matrix3d sqrt_information;
};

}  // namespace geoposed::slam::residuals
