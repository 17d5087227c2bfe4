#include "geoposed/slam/residuals/gnss_bias_prior_error.hpp"

#include <ceres/autodiff_cost_function.h>

namespace geoposed::slam::residuals {

ceres::CostFunction* GnssBiasPriorError::create(const Eigen::Vector3d& b_prior_W,
                                                const Eigen::Matrix3d& sqrt_information_3) {
  return new ceres::AutoDiffCostFunction<GnssBiasPriorError, 3, 3>(
      new GnssBiasPriorError(b_prior_W, sqrt_information_3));
}

}  // namespace geoposed::slam::residuals
