#include "geoposed/slam/residuals/gnss_biased_anchor_error.hpp"

#include <ceres/autodiff_cost_function.h>

namespace geoposed::slam::residuals {

ceres::CostFunction* GnssBiasedAnchorError::create(const Eigen::Vector3d& p_W_antenna_measured,
                                                   const Eigen::Vector3d& p_C_antenna_lever,
                                                   const Eigen::Matrix3d& sqrt_information_W) {
  return new ceres::AutoDiffCostFunction<GnssBiasedAnchorError, 3, 4, 3, 3>(
      new GnssBiasedAnchorError(p_W_antenna_measured, p_C_antenna_lever, sqrt_information_W));
}

}  // namespace geoposed::slam::residuals
