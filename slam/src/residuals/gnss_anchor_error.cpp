#include "geoposed/slam/residuals/gnss_anchor_error.hpp"

#include <ceres/autodiff_cost_function.h>

namespace geoposed::slam::residuals {

ceres::CostFunction* GnssAnchorError::create(const Eigen::Vector3d& p_W_antenna_measured,
                                             const Eigen::Vector3d& p_C_antenna_lever,
                                             const Eigen::Matrix3d& sqrt_information_W) {
  return new ceres::AutoDiffCostFunction<GnssAnchorError, 3, 4, 3>(
      new GnssAnchorError(p_W_antenna_measured, p_C_antenna_lever, sqrt_information_W));
}

}  // namespace geoposed::slam::residuals
