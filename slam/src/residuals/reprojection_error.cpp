#include "geoposed/slam/residuals/reprojection_error.hpp"

#include <ceres/autodiff_cost_function.h>

namespace geoposed::slam::residuals {

ceres::CostFunction* ReprojectionError::create(const Eigen::Vector2d& xy_observed, double sigma) {
  return new ceres::AutoDiffCostFunction<ReprojectionError, 2, 4, 3, 3>(
      new ReprojectionError(xy_observed, sigma));
}

}  // namespace geoposed::slam::residuals
