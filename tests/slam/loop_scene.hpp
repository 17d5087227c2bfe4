#pragma once
// A synthetic SLAM map with a loop, for the loop-closure tests and benchmark: a camera
// walks round a square (half size 8 m, a keyframe every metre, one per second), looking
// outwards at the walls of a larger square (half size 15 m) covered with points, and
// walks on past its start, so that the last keyframes see the first keyframes' points
// again, under new feature ids (as the tracker gives after a lost track).
//
// The map is what a drifting visual odometry would have built: keyframe k's estimate is
// D_k * T_true_k with a drift D_k (yaw and translation) growing with k from D_0 = I, and
// every feature track's point is placed with the drift of the keyframe that first saw
// it; the bearings are those of the drifted map plus pixel noise (so the map is locally
// consistent and only the loop reveals the drift). Every observation carries its point's
// ORB-like descriptor with a few bits flipped.

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <map>
#include <random>
#include <vector>

#include "geoposed/slam/slam_map.hpp"

namespace geoposed::slam::testing {

struct LoopScene {
  SlamMap map;
  std::vector<Pose> T_W_C_true;  ///< by keyframe id (0, 1, ...)
  std::vector<Eigen::Vector3d> points_true;
  std::map<std::uint64_t, int> point_of_feature;  ///< feature id -> physical point
  int lap_keyframes = 0;  ///< keyframes per lap (keyframe lap_keyframes + i is at i)
};

struct LoopSceneOptions {
  int extra_keyframes = 12;       ///< past the start (the overlap)
  double yaw_drift_rad = 0.0006;  ///< per keyframe
  Eigen::Vector3d drift_m_per_keyframe{0.012, 0.008, 0.002};
  double pixel_noise = 0.3;       ///< [px] at focal 500
  int descriptor_bit_flips = 10;  ///< of 256, per observation
  std::uint64_t seed = 3;
};

inline double loop_uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * (static_cast<double>(rng() >> 11) * 0x1.0p-53);
}

/// A point on the square path of half size `h` at arc length s (counter-clockwise from
/// (-h, -h), going east first), and the direction of travel.
inline void square_path(double h, double s, Eigen::Vector3d& p, Eigen::Vector3d& dir) {
  const double side = 2 * h;
  s = std::fmod(s, 4 * side);
  const int k = static_cast<int>(s / side);
  const double u = s - k * side;
  const Eigen::Vector3d corners[4] = {{-h, -h, 0}, {h, -h, 0}, {h, h, 0}, {-h, h, 0}};
  dir = (corners[(k + 1) % 4] - corners[k]).normalized();
  p = corners[k] + u * dir;
}

/// Camera looking to the right of the direction of travel (outwards), z_W up.
inline Eigen::Quaterniond looking_right(const Eigen::Vector3d& dir) {
  const Eigen::Vector3d z_C = Eigen::Vector3d(dir.y(), -dir.x(), 0).normalized();
  const Eigen::Vector3d y_C(0, 0, -1);
  const Eigen::Vector3d x_C = y_C.cross(z_C);
  Eigen::Matrix3d R_WC;
  R_WC.col(0) = x_C;
  R_WC.col(1) = y_C;
  R_WC.col(2) = z_C;
  return Eigen::Quaterniond(R_WC).normalized();
}

inline LoopScene make_loop_scene(const LoopSceneOptions& o = {}) {
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> n(0.0, 1.0);
  LoopScene scene;
  const double h = 8.0, wall = 15.0;
  // Points on the four walls, z in [-3, 3], 0.2 m apart along the wall (jittered).
  std::vector<OrbDescriptor> descriptors;
  for (int side = 0; side < 4; ++side)
    for (double u = -wall; u < wall; u += 0.2) {
      const double a = u + loop_uniform(rng, 0.0, 0.15), z = loop_uniform(rng, -3.0, 3.0);
      Eigen::Vector3d p;
      if (side == 0) p = {a, -wall, z};
      if (side == 1) p = {wall, a, z};
      if (side == 2) p = {-a, wall, z};
      if (side == 3) p = {-wall, -a, z};
      scene.points_true.push_back(p);
      OrbDescriptor d;
      for (auto& b : d) b = static_cast<std::uint8_t>(rng() & 0xFF);
      descriptors.push_back(d);
    }
  scene.lap_keyframes = static_cast<int>(8 * h);
  const int n_kf = scene.lap_keyframes + o.extra_keyframes;
  std::vector<Pose> T_est;
  for (int k = 0; k < n_kf; ++k) {
    Eigen::Vector3d p, dir;
    square_path(h, 0.5 + k, p, dir);
    scene.T_W_C_true.push_back(Pose{looking_right(dir), p});
    const Pose D{
        Eigen::Quaterniond(Eigen::AngleAxisd(o.yaw_drift_rad * k, Eigen::Vector3d::UnitZ())),
        o.drift_m_per_keyframe * k};
    T_est.push_back(D * scene.T_W_C_true.back());
  }
  // Feature tracks: a point visible in consecutive keyframes keeps its feature id.
  std::map<int, std::uint64_t> track_of_point;  // physical point -> live feature id
  std::map<std::uint64_t, std::vector<std::uint64_t>> observers;
  std::map<std::uint64_t, Eigen::Vector3d> p_est;
  std::uint64_t next_feature = 1;
  const double f = 500.0;
  for (int k = 0; k < n_kf; ++k) {
    Keyframe kf;
    kf.id = static_cast<std::uint64_t>(k);
    kf.t_ns = static_cast<TimestampNs>(k) * kNanosecondsPerSecond;
    kf.T_W_C = T_est[static_cast<std::size_t>(k)];
    kf.T_W_C_prior = kf.T_W_C;
    kf.prior_covariance.setZero();
    kf.prior_covariance.diagonal() << 0.25, 0.25, 0.25, 1e-4, 1e-4, 1e-4;
    std::map<int, std::uint64_t> live;
    const Pose T_C_W_true = scene.T_W_C_true[static_cast<std::size_t>(k)].inverse();
    for (int j = 0; j < static_cast<int>(scene.points_true.size()); ++j) {
      const Eigen::Vector3d p_C = T_C_W_true * scene.points_true[static_cast<std::size_t>(j)];
      if (p_C.z() < 1.0 || p_C.z() > 30.0) continue;
      const Eigen::Vector2d xy = p_C.head<2>() / p_C.z();
      if (std::abs(xy.x()) > 0.6 || std::abs(xy.y()) > 0.45) continue;
      std::uint64_t fid;
      if (const auto it = track_of_point.find(j); it != track_of_point.end()) {
        fid = it->second;
      } else {
        fid = next_feature++;
        // The track's point, placed with this keyframe's drift.
        const Pose D = T_est[static_cast<std::size_t>(k)] *
                       scene.T_W_C_true[static_cast<std::size_t>(k)].inverse();
        p_est[fid] = D * scene.points_true[static_cast<std::size_t>(j)];
        scene.point_of_feature[fid] = j;
      }
      live[j] = fid;
      // The bearing the drifted map predicts, with pixel noise.
      Eigen::Vector3d b = kf.T_W_C.inverse() * p_est[fid];
      b /= b.z();
      b.x() += o.pixel_noise / f * n(rng);
      b.y() += o.pixel_noise / f * n(rng);
      kf.bearings[fid] = b.normalized();
      OrbDescriptor d = descriptors[static_cast<std::size_t>(j)];
      for (int i = 0; i < o.descriptor_bit_flips; ++i) {
        const auto bit = static_cast<unsigned>(rng() % 256);
        d[bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
      }
      kf.descriptors[fid] = d;
      observers[fid].push_back(kf.id);
    }
    track_of_point = std::move(live);
    scene.map.add_keyframe(std::move(kf));
  }
  for (const auto& [fid, kfs] : observers) scene.map.set_point(fid, p_est[fid], kfs);
  return scene;
}

}  // namespace geoposed::slam::testing
