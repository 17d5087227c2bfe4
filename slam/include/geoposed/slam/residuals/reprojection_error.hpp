#pragma once
// Reprojection residual: a point p_W seen by a camera at T_W_C at undistorted normalised
// image coordinates xy (x/z, y/z in C, OpenCV axes), in standard deviations.
//
//   p_C = R_WC^T (p_W - p_WC),   r = (p_C.xy / p_C.z - xy) / sigma      (2 values)
//
// Parameter blocks (Ceres autodiff): q_WC [4: x y z w, Eigen's order, unit], p_WC [3],
// p_W [3]. Returns false (the step is rejected) when the point is not in front of the
// camera (p_C.z <= kMinDepth).

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace ceres {
class CostFunction;
}

namespace geoposed::slam::residuals {

struct ReprojectionError {
  /// Points closer than this along the optical axis [m] have no projection.
  static constexpr double kMinDepth = 1e-6;

  /// Invariant: sigma > 0 and finite (the caller checks).
  ReprojectionError(const Eigen::Vector2d& xy_observed, double sigma)
      : xy(xy_observed), sqrt_information(1.0 / sigma) {}

  template <typename T>
  bool operator()(const T* q_WC_xyzw, const T* p_WC_data, const T* p_W_data, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q_WC(q_WC_xyzw);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> p_WC(p_WC_data);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> p_W(p_W_data);
    const Eigen::Matrix<T, 3, 1> p_C = q_WC.conjugate() * (p_W - p_WC);
    if (!(p_C.z() > T(kMinDepth))) return false;
    residual[0] = (p_C.x() / p_C.z() - T(xy.x())) * T(sqrt_information);
    residual[1] = (p_C.y() / p_C.z() - T(xy.y())) * T(sqrt_information);
    return true;
  }

  /// The autodiff cost function (2 residuals; blocks 4, 3, 3). The caller owns it.
  static ceres::CostFunction* create(const Eigen::Vector2d& xy_observed, double sigma);

  Eigen::Vector2d xy;
  double sqrt_information;  ///< 1 / sigma
};

}  // namespace geoposed::slam::residuals
