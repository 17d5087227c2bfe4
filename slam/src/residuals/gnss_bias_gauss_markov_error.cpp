#include "geoposed/slam/residuals/gnss_bias_gauss_markov_error.hpp"

#include <ceres/autodiff_cost_function.h>

namespace geoposed::slam::residuals {

ceres::CostFunction* GnssBiasGaussMarkovError::create(double phi_ab,
                                                      const Eigen::Matrix3d& sqrt_information_3) {
  return new ceres::AutoDiffCostFunction<GnssBiasGaussMarkovError, 3, 3, 3>(
      new GnssBiasGaussMarkovError(phi_ab, sqrt_information_3));
}

}  // namespace geoposed::slam::residuals
