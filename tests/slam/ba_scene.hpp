#pragma once
// A synthetic bundle-adjustment scene for the tests and the benchmark: keyframes on a
// curved path (x along the path, lateral and vertical wiggle so that GNSS anchors fix
// every rotation), all looking along +y of W; points in a slab 7-15 m ahead; noise-free
// observations of every point in each camera's 0.7 x 0.5 (normalised) field of view.

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <random>

#include "geoposed/slam/bundle_adjuster.hpp"

namespace geoposed::slam::testing {

inline double uniform(std::mt19937_64& rng, double lo, double hi) {
  // Not std::uniform_real_distribution: its output is not specified across libraries.
  return lo + (hi - lo) * (static_cast<double>(rng() >> 11) * 0x1.0p-53);
}

inline Eigen::Vector3d uniform_vector(std::mt19937_64& rng, double half_width) {
  return {uniform(rng, -half_width, half_width), uniform(rng, -half_width, half_width),
          uniform(rng, -half_width, half_width)};
}

/// R_WC of a camera looking along W's +y (x_C = +x_W, y_C = -z_W, z_C = +y_W).
inline Eigen::Quaterniond looking_north() {
  Eigen::Matrix3d R_WC;
  R_WC << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  return Eigen::Quaterniond(R_WC);
}

inline Pose scene_keyframe_pose(int i) {
  Pose T_W_C;
  T_W_C.p = Eigen::Vector3d(1.0 * i, 1.5 * std::sin(0.6 * i), 0.3 * std::sin(0.9 * i));
  T_W_C.q = Eigen::AngleAxisd(0.05 * std::sin(1.3 * i), Eigen::Vector3d::UnitZ()) *
            looking_north() * Eigen::AngleAxisd(0.03 * std::cos(0.7 * i), Eigen::Vector3d::UnitX());
  return T_W_C;
}

/// The true scene: keyframe ids 100 + i, point ids 1000 + j; nothing fixed.
inline BaProblem make_scene(int keyframes, int points, std::uint64_t seed = 7) {
  std::mt19937_64 rng(seed);
  BaProblem problem;
  for (int i = 0; i < keyframes; ++i) {
    problem.keyframes.push_back(
        {static_cast<std::uint64_t>(100 + i), scene_keyframe_pose(i), false});
  }
  for (int j = 0; j < points; ++j) {
    const Eigen::Vector3d p_W(uniform(rng, -4.0, keyframes + 3.0), uniform(rng, 7.0, 15.0),
                              uniform(rng, -3.0, 3.0));
    problem.points.push_back({static_cast<std::uint64_t>(1000 + j), p_W, false});
  }
  for (const auto& kf : problem.keyframes) {
    const Pose T_C_W = kf.T_W_C.inverse();
    for (const auto& pt : problem.points) {
      const Eigen::Vector3d p_C = T_C_W * pt.p_W;
      if (p_C.z() < 0.5) continue;
      const Eigen::Vector2d xy = p_C.head<2>() / p_C.z();
      if (std::abs(xy.x()) > 0.7 || std::abs(xy.y()) > 0.5) continue;
      problem.observations.push_back({kf.id, pt.id, xy, 1.0 / 500.0});
    }
  }
  return problem;
}

/// Moves every non-fixed keyframe (rotation up to rot_rad about a random axis, position
/// up to pos_m per axis) and point (up to point_m per axis).
inline void perturb(BaProblem& problem, double rot_rad, double pos_m, double point_m,
                    std::uint64_t seed = 11) {
  std::mt19937_64 rng(seed);
  for (auto& kf : problem.keyframes) {
    const Eigen::Vector3d axis = uniform_vector(rng, 1.0).normalized();
    const double angle = uniform(rng, -rot_rad, rot_rad);
    const Eigen::Vector3d dp = uniform_vector(rng, pos_m);
    if (kf.fixed) continue;
    kf.T_W_C.q = (kf.T_W_C.q * Eigen::AngleAxisd(angle, axis)).normalized();
    kf.T_W_C.p += dp;
  }
  for (auto& pt : problem.points) {
    const Eigen::Vector3d dp = uniform_vector(rng, point_m);
    if (!pt.fixed) pt.p_W += dp;
  }
}

}  // namespace geoposed::slam::testing
