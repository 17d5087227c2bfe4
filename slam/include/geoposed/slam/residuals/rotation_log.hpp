#pragma once
// The SO(3) logarithm of a unit quaternion, templated so that it works on ceres::Jet
// (the autodiff residuals) as well as on double. Shared by the pose residuals.

#include <Eigen/Geometry>
#include <cmath>

namespace geoposed::slam::residuals {

/// Log(q): the rotation vector theta * axis (|theta| <= pi, the shorter way round) of the
/// unit quaternion q. Smooth at the identity (first order there: 2 * q.vec() / q.w()).
template <typename T>
Eigen::Matrix<T, 3, 1> rotation_log(const Eigen::Quaternion<T>& q) {
  using std::atan2;
  using std::sqrt;
  T w = q.w();
  Eigen::Matrix<T, 3, 1> v = q.vec();
  if (w < T(0)) {  // q and -q are one rotation: take the one with w >= 0
    w = -w;
    v = -v;
  }
  const T sin_squared = v.squaredNorm();
  if (sin_squared > T(0)) {
    const T sin_half = sqrt(sin_squared);
    return v * (T(2) * atan2(sin_half, w) / sin_half);
  }
  return v * (T(2) / w);
}

}  // namespace geoposed::slam::residuals
