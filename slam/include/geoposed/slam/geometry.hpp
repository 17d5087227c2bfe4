#pragma once
// Multi-view geometry for SLAM, on unit bearing vectors in the camera frame: OpenGV's
// minimal solvers inside its RANSAC, non-linear refinement on the inliers, and
// triangulation with the checks a map point needs.
//
// Deterministic: RANSAC is seeded from RansacConfig::seed (never from the clock), so the
// same input gives the same result. Thresholds are angles (rad) between a bearing and
// the model's prediction; a pixel threshold converts as px / CameraModel::focal_px().

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

#include "geoposed/core/pose.hpp"

namespace geoposed::slam {

using Bearings = std::vector<Eigen::Vector3d>;

struct RansacConfig {
  double threshold_rad = 2.0 / 500.0;  ///< ~2 px at 500 px focal length
  int max_iterations = 200;
  double probability = 0.99;
  std::uint64_t seed = 1;
};

/// A relative pose between two views: T_1_2 maps points from camera 2 into camera 1.
struct RelativePoseResult {
  bool ok = false;
  Pose T_1_2;                ///< translation of unit norm when the scale is unknown
  std::vector<int> inliers;  ///< indices into the correspondences, ascending
};

/// Relative pose from correspondences f1[i] <-> f2[i] (>= 5): 5-point (Nister) RANSAC,
/// then non-linear refinement on the inliers. Translation has unit norm.
RelativePoseResult relative_pose_ransac(const Bearings& f1, const Bearings& f2,
                                        const RansacConfig& config = {});

/// Translation only, the rotation R_1_2 known (e.g. from the IMU): 2-point RANSAC.
/// Translation has unit norm. Needs >= 2 correspondences.
RelativePoseResult translation_ransac(const Bearings& f1, const Bearings& f2,
                                      const Eigen::Matrix3d& R_1_2,
                                      const RansacConfig& config = {});

/// An absolute camera pose T_W_C from bearings in C and the points they see, in W.
struct AbsolutePoseResult {
  bool ok = false;
  Pose T_W_C;
  std::vector<int> inliers;  ///< ascending
};

/// P3P (Kneip) RANSAC, then non-linear refinement on the inliers. Needs >= 4 points.
AbsolutePoseResult absolute_pose_ransac(const Bearings& f_C,
                                        const std::vector<Eigen::Vector3d>& p_W,
                                        const RansacConfig& config = {});

/// Non-linear refinement of T_W_C on the given correspondences (all treated as inliers),
/// starting from `initial`.
Pose refine_absolute_pose(const Bearings& f_C, const std::vector<Eigen::Vector3d>& p_W,
                          const Pose& initial);

/// The angle [rad] between a bearing and the direction to point p_W from pose T_W_C.
double bearing_error_rad(const Pose& T_W_C, const Eigen::Vector3d& f_C,
                         const Eigen::Vector3d& p_W);

struct TriangulationConfig {
  double min_parallax_rad = 1.0 * 3.14159265358979 / 180.0;  ///< between the rays
  double max_error_rad = 3.0 / 500.0;  ///< bearing error in every view
  double max_depth_m = 500.0;
};

/// One view of a point: the camera pose and the bearing in that camera.
struct View {
  Pose T_W_C;
  Eigen::Vector3d f_C;
};

/// The point p_W seen in all views (>= 2): linear triangulation, then checked: in front
/// of every camera, largest parallax between any two rays >= min_parallax_rad, bearing
/// error <= max_error_rad in every view, depth <= max_depth_m. nullopt if a check fails.
std::optional<Eigen::Vector3d> triangulate(const std::vector<View>& views,
                                           const TriangulationConfig& config = {});

}  // namespace geoposed::slam
