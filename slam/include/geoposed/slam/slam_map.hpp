#pragma once
// SlamMap: the keyframes and map points of one metric map in the world frame W.
//
// A map point is identified by the id of the feature track it was triangulated from
// (FeatureTracker ids are unique for its lifetime), so a frame's features find their
// points by id. Invariants: every observation a point lists is a keyframe of the map
// that holds that feature id in `bearings`; a point has >= 2 observations (one with
// fewer is erased).

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include "geoposed/core/pose.hpp"
#include "geoposed/core/time.hpp"
#include "geoposed/slam/bundle_adjuster.hpp"
#include "geoposed/slam/keyframe_descriptors.hpp"

namespace geoposed::slam {

struct Keyframe {
  std::uint64_t id = 0;
  TimestampNs t_ns = 0;
  Pose T_W_C;        ///< current estimate
  Pose T_W_C_prior;  ///< the filter's camera pose at t_ns
  Eigen::Matrix<double, 6, 6> prior_covariance = Eigen::Matrix<double, 6, 6>::Identity();
  /// Unit bearings in C of the features seen in this keyframe, by feature id.
  std::map<std::uint64_t, Eigen::Vector3d> bearings;
  /// ORB descriptors of (some of) those features, by feature id (loop closure); empty
  /// when the keyframe has none.
  DescriptorMap descriptors;
  std::optional<BaGnssAnchor> anchor;  ///< a GNSS fix at (about) t_ns, once it arrived
  /// The GNSS receiver's correlated error at that fix (W), estimated with the map when
  /// VisualSlamConfig::gnss_bias is on; set together with `anchor`.
  std::optional<Eigen::Vector3d> gnss_bias_W;
  /// A loop closed against a retired map: this keyframe's pose there (loop_closer.hpp).
  std::optional<BaPosePrior> loop_prior;
  std::uint32_t revision = 0;
  bool published = false;  ///< a KeyframeUpdate was given (the next one is revision + 1)
  /// False in a vision-only map (no filter pose): T_W_C_prior is then the keyframe's own
  /// first estimate and bundle adjustment gives it no pose or relative-pose prior.
  bool has_prior = true;
  /// Held fixed by every bundle adjustment: the gauge of a vision-only map (its first two
  /// keyframes: placement, rotation and scale).
  bool gauge_fixed = false;
};

struct MapPoint {
  std::uint64_t id = 0;  ///< the feature id
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  std::vector<std::uint64_t> keyframes;  ///< observing keyframes, ascending
};

class SlamMap {
 public:
  bool empty() const { return keyframes_.empty(); }
  const std::map<std::uint64_t, Keyframe>& keyframes() const { return keyframes_; }
  const std::map<std::uint64_t, MapPoint>& points() const { return points_; }
  Keyframe& keyframe(std::uint64_t id) { return keyframes_.at(id); }
  const Keyframe& last_keyframe() const { return keyframes_.rbegin()->second; }
  Keyframe& last_keyframe() { return keyframes_.rbegin()->second; }
  const MapPoint* point(std::uint64_t id) const;

  /// Adds a keyframe; its id must be larger than every id in the map.
  Keyframe& add_keyframe(Keyframe keyframe);
  /// Adds (or moves) point `id` at p_W, observed by `keyframes` (each must hold the id).
  void set_point(std::uint64_t id, const Eigen::Vector3d& p_W,
                 std::vector<std::uint64_t> keyframes);
  /// Records that keyframe `keyframe_id` (holding the feature) sees existing point `id`.
  void add_observation(std::uint64_t id, std::uint64_t keyframe_id);
  /// Removes one observation; erases the point when fewer than 2 remain.
  void remove_observation(std::uint64_t id, std::uint64_t keyframe_id);
  void erase_point(std::uint64_t id);
  void clear();

 private:
  std::map<std::uint64_t, Keyframe> keyframes_;
  std::map<std::uint64_t, MapPoint> points_;
};

}  // namespace geoposed::slam
