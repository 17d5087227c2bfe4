#pragma once
// Multi-view geometry for SLAM, on unit bearing vectors in the camera frame: OpenGV's
// minimal solvers inside its RANSAC, non-linear refinement on the inliers, and
// triangulation with the checks a map point needs.
//
// Deterministic: RANSAC is seeded from RansacConfig::seed (never from the clock), so the
// same input gives the same result. Thresholds are angles (rad) between a bearing and
// the model's prediction; a pixel threshold converts as px / CameraModel::focal_px().
// For two-view models (relative pose, translation) the inlier test is on the root mean
// square of the two views' angles to the triangulated point.
//
// Garbage in (sizes that differ, too few correspondences, NaN or zero bearings, a
// degenerate scene) gives ok = false and `error` saying why; nothing here throws.

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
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
  /// Median over the inliers of the angle between f1 and R_1_2 f2 [rad]: the parallax
  /// the translation was seen with (an initialiser's "enough baseline?" test).
  double median_parallax_rad = 0;
  std::string error;  ///< why ok is false (empty when ok)
};

/// Relative pose from correspondences f1[i] <-> f2[i] (>= 6: the 5-point solver has up
/// to 10 solutions, a sixth picks one): 5-point (Nister) RANSAC, then non-linear
/// refinement on the inliers. Translation has unit norm. ok = false also when the
/// inlier bearings lie in one plane (one image line), or fewer than 6 inliers show
/// parallax above the threshold (a pure rotation: the translation is not observable).
RelativePoseResult relative_pose_ransac(const Bearings& f1, const Bearings& f2,
                                        const RansacConfig& config = {});

/// Translation only, the rotation R_1_2 known (e.g. from the IMU): 2-point RANSAC, then
/// linear least squares of the epipolar constraint on the inliers (the rotation is kept).
/// Translation has unit norm. Needs >= 2 correspondences; ok = false when R_1_2 is not a
/// rotation, all inlier bearings have one direction, or fewer than 2 inliers show
/// parallax above the threshold.
RelativePoseResult translation_ransac(const Bearings& f1, const Bearings& f2,
                                      const Eigen::Matrix3d& R_1_2,
                                      const RansacConfig& config = {});

/// A rotation between two views with no (or unobservable) translation: f1 = R_1_2 f2.
struct RotationResult {
  bool ok = false;
  Eigen::Matrix3d R_1_2 = Eigen::Matrix3d::Identity();
  std::vector<int> inliers;  ///< ascending
  std::string error;         ///< why ok is false (empty when ok)
};

/// Rotation only (a camera turning about its centre, or scene points far away): OpenGV's
/// RotationOnlySacProblem (Arun on 3 correspondences) in RANSAC, refit on the inliers
/// and re-selected. The threshold is the angle between f1 and R_1_2 f2. Needs >= 3
/// correspondences; ok = false with fewer than 3 inliers or inliers all one direction.
RotationResult rotation_ransac(const Bearings& f1, const Bearings& f2,
                               const RansacConfig& config = {});

/// An absolute camera pose T_W_C from bearings in C and the points they see, in W.
struct AbsolutePoseResult {
  bool ok = false;
  Pose T_W_C;
  std::vector<int> inliers;  ///< ascending
  std::string error;         ///< why ok is false (empty when ok)
};

/// P3P (Kneip) RANSAC, then non-linear refinement on the inliers. Needs >= 4 points;
/// ok = false when fewer than 4 inliers remain or they lie on one line.
AbsolutePoseResult absolute_pose_ransac(const Bearings& f_C,
                                        const std::vector<Eigen::Vector3d>& p_W,
                                        const RansacConfig& config = {});

/// Non-linear refinement of T_W_C on the given correspondences (all treated as inliers),
/// starting from `initial`. Returns `initial` unchanged when the input cannot be used
/// (sizes differ, fewer than 3 correspondences, a non-finite value) or the refinement
/// does not give a finite pose.
Pose refine_absolute_pose(const Bearings& f_C, const std::vector<Eigen::Vector3d>& p_W,
                          const Pose& initial);

/// The angle [rad] between a bearing and the direction to point p_W from pose T_W_C, in
/// [0, pi]; +infinity when it is undefined (the point at the camera centre, a zero or
/// non-finite bearing), so that it never passes a threshold.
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

/// Why triangulate_checked() gave no point (kOk: it gave one). Checked in this order.
enum class TriangulationStatus {
  kOk,
  kTooFewViews,   ///< fewer than 2 views
  kInvalidInput,  ///< a non-finite pose or bearing, or a zero bearing
  kLowParallax,   ///< largest angle between two rays < min_parallax_rad
  kBehindCamera,  ///< the point is behind a camera (or at infinity)
  kLargeError,    ///< bearing error > max_error_rad in some view
  kTooFar,        ///< distance along a ray > max_depth_m
};

/// The name of a status ("ok", "low parallax", ...), for logs and summaries.
const char* to_string(TriangulationStatus status);

struct TriangulationResult {
  TriangulationStatus status = TriangulationStatus::kTooFewViews;
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  ///< valid when status == kOk
};

/// The point p_W seen in all views (>= 2): linear triangulation (OpenGV's for two views,
/// the same DLT over all views for more), then checked: in front of every camera,
/// largest parallax between any two rays >= min_parallax_rad, bearing error <=
/// max_error_rad in every view, distance along every ray <= max_depth_m.
TriangulationResult triangulate_checked(const std::vector<View>& views,
                                        const TriangulationConfig& config = {});

/// triangulate_checked()'s point, nullopt if a check fails.
std::optional<Eigen::Vector3d> triangulate(const std::vector<View>& views,
                                           const TriangulationConfig& config = {});

}  // namespace geoposed::slam
