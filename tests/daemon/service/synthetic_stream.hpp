#pragma once
// The deterministic pose stream of fake_publisher, shared with the tests that check
// what clients receive against it.

#include <cmath>
#include <numbers>

#include "geoposed/core/geodesy.hpp"
#include "geoposed/core/pose_estimate.hpp"

namespace geoposed::testing {

inline const Geodetic kSyntheticOrigin{48.137, 11.575, 520.0};
/// UTC minus host time of the stream's GNSS fixes (UTC 2026-12-11T14:40:00 at t = 0).
inline constexpr std::int64_t kSyntheticUtcMinusHost = 1'797'000'000'000'000'000LL;

/// Pose number i: a 20 m circle at 0.5 rad/s, body x along the velocity, small roll.
inline PoseEstimate synthetic_pose(int i, double rate_hz) {
  const double t = i / rate_hz;
  const double w = 0.5, r = 20.0;
  PoseEstimate e;
  e.t_ns = 1'000'000'000LL + static_cast<TimestampNs>(std::llround(i * 1e9 / rate_hz));
  e.p_WX = Eigen::Vector3d(r * std::cos(w * t), r * std::sin(w * t), 1.0 + 0.1 * std::sin(t));
  e.v_WX = Eigen::Vector3d(-r * w * std::sin(w * t), r * w * std::cos(w * t), 0.1 * std::cos(t));
  e.q_WX = Eigen::AngleAxisd(w * t + std::numbers::pi / 2, Eigen::Vector3d::UnitZ()) *
           Eigen::AngleAxisd(0.05 * std::sin(t), Eigen::Vector3d::UnitX());
  Eigen::Matrix<double, 6, 6> P = Eigen::Matrix<double, 6, 6>::Zero();
  P.diagonal() << 0.04, 0.09, 0.25, 1e-4, 1e-4, 4e-4;
  e.covariance = P;
  e.initialised = true;
  return e;
}

}  // namespace geoposed::testing
