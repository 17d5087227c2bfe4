#pragma once
// A rotation read from a file as four numbers, made a unit quaternion without overflow.

#include <Eigen/Geometry>

#include <cmath>
#include <optional>

namespace geoposed::bench {

/// The unit quaternion of (w, x, y, z), or nothing when it is not a rotation: a value not
/// finite, or a norm below 1e-6 (a zero quaternion). The norm is Eigen's stableNorm, so
/// components near the double range (1e200) normalise instead of overflowing to 0.
inline std::optional<Eigen::Quaterniond> unit_quaternion(double w, double x, double y, double z) {
  Eigen::Quaterniond q(w, x, y, z);
  if (!q.coeffs().allFinite()) return std::nullopt;
  const double n = q.coeffs().stableNorm();
  if (!(n >= 1e-6) || !std::isfinite(n)) return std::nullopt;
  q.coeffs() /= n;
  return q;
}

}  // namespace geoposed::bench
