#include "geoposed/slam/residuals/pose_prior_error.hpp"

#include <ceres/autodiff_cost_function.h>

namespace geoposed::slam::residuals {

ceres::CostFunction* PosePriorError::create(const Pose& T_W_C_prior,
                                            const Matrix6d& sqrt_information_6) {
  return new ceres::AutoDiffCostFunction<PosePriorError, 6, 4, 3>(
      new PosePriorError(T_W_C_prior, sqrt_information_6));
}

}  // namespace geoposed::slam::residuals
