#include "geoposed/slam/residuals/relative_pose_error.hpp"

#include <ceres/autodiff_cost_function.h>

namespace geoposed::slam::residuals {

ceres::CostFunction* RelativePoseError::create(const Pose& T_Ca_Cb_measured,
                                               const Matrix6d& sqrt_information_6) {
  return new ceres::AutoDiffCostFunction<RelativePoseError, 6, 4, 3, 4, 3>(
      new RelativePoseError(T_Ca_Cb_measured, sqrt_information_6));
}

}  // namespace geoposed::slam::residuals
