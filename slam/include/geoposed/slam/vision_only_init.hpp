#pragma once
// VisionOnlyInitialiser: how VisualSlam starts a map without the filter's priors (no GNSS:
// the filter never initialises). The world frame W is the first reference frame's camera
// centre, gravity-aligned when the IMU gives an attitude (z up, yaw arbitrary; else W's
// axes are that camera's), and the scale is arbitrary: the first baseline is
// `baseline` (1) units long. Such a map is neither metric nor geo-registered.
//
// Per frame (bearings by feature id):
//   no reference yet        -> this frame is the reference; its pose defines W
//   rotation to the reference (rotation_ransac) ...
//     no translation seen (the 5-point's median parallax < min_parallax_rad)
//                           -> a rotation-only pose: the reference's centre, the rotation
//                              from the images (a camera turning or standing still:
//                              nothing can be triangulated, yet its orientation is known)
//     else                  -> 5-point RANSAC (relative_pose_ransac) and triangulation of
//                              its inliers with the two poses: the two-keyframe map
//   too few features shared -> the current frame (with its rotation-only pose) becomes the
//                              reference (the chain keeps W)
//   none left to fit a rotation (the tracks broke: a gap in the images)
//                           -> no pose; the reference is dropped and the next frame
//                              starts a new W
// A plain deterministic object; it keeps only the reference.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <optional>
#include <utility>
#include <vector>

#include "geoposed/core/pose.hpp"
#include "geoposed/core/time.hpp"
#include "geoposed/slam/geometry.hpp"

namespace geoposed::slam {

struct VisionOnlyInitConfig {
  double min_parallax_rad = 2.5 * 3.14159265358979 / 180.0;  ///< median, rotation-compensated
  int min_features = 40;  ///< for a reference, and shared with it before re-referencing
  int min_points = 30;    ///< triangulated points for a map
  int min_rotation_inliers = 15;  ///< fewer: no pose for the frame
  /// The 5-point runs when fewer of the shared features than this fit the rotation, or
  /// the rotation-compensated parallax exceeds a quarter of min_parallax_rad.
  double rotation_inlier_ratio = 0.9;
  double baseline = 1.0;  ///< length of the first baseline: the map's (arbitrary) unit
  RansacConfig ransac;
  TriangulationConfig triangulation;
};

/// A two-keyframe map: the reference and the current frame.
struct VisionOnlyMap {
  TimestampNs t0_ns = 0, t1_ns = 0;
  Pose T_W_C0, T_W_C1;
  std::map<std::uint64_t, Eigen::Vector3d> bearings0, bearings1;
  std::vector<std::pair<std::uint64_t, Eigen::Vector3d>> points;  ///< feature id, p_W
};

struct VisionOnlyStep {
  std::optional<Pose> T_W_C;   ///< this frame's pose, when there is one
  bool rotation_only = false;  ///< T_W_C holds the reference's centre (no parallax yet)
  bool new_reference = false;  ///< this frame became the reference (with pose T_W_C)
  std::optional<VisionOnlyMap> map;  ///< set when a map was initialised (T_W_C = T_W_C1)
};

class VisionOnlyInitialiser {
 public:
  explicit VisionOnlyInitialiser(VisionOnlyInitConfig config = {}) : config_(config) {}

  /// One frame's bearings; `q_W_C_hint` orients a new W (gravity-aligned camera attitude
  /// from the IMU), used only for the very first reference.
  VisionOnlyStep process(TimestampNs t_ns, const std::map<std::uint64_t, Eigen::Vector3d>& bearings,
                         const std::optional<Eigen::Quaterniond>& q_W_C_hint);
  /// Forget the reference and W (the next frame starts a new W).
  void reset();
  bool has_reference() const { return reference_.has_value(); }

 private:
  struct Reference {
    TimestampNs t_ns = 0;
    Pose T_W_C;
    std::map<std::uint64_t, Eigen::Vector3d> bearings;
  };
  VisionOnlyInitConfig config_;
  std::optional<Reference> reference_;
};

}  // namespace geoposed::slam
