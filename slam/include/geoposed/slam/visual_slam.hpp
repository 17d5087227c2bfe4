#pragma once
// VisualSlam: keyframe monocular SLAM anchored to GNSS (issue 12), as one plain,
// deterministic object. The daemon feeds it camera frames, each with the fused filter's
// camera pose at the frame's exposure time as a prior, and GNSS fixes; it returns the
// refined camera pose of each frame and the keyframes it refined.
//
//   frame -> FeatureTracker -> (no map) initialise: 5-point RANSAC between two keyframes
//                                       with parallax, triangulate; scale and placement from
//                                       the fused poses (the map is metric and in W at once)
//                           -> (map)    track: P3P RANSAC against map points, refined, the
//                                       fused pose as prior; keyframe policy
//            new keyframe  -> triangulate new points; local bundle adjustment over a
//                             sliding window (reprojection + GNSS anchors + IMU-track
//                             relative poses); cull points
//            new keyframe  -> loop closure (loop_closer.hpp): ORB descriptors at its
//                             features, old keyframes nearby matched and verified (P3P
//                             RANSAC); the matched points merged, then a global BA
//   finish()               -> global bundle adjustment over all keyframes
//
// No threads, no I/O: the same inputs in the same order give the same outputs. The
// daemon decides which thread runs it (and, live, drops frames when it falls behind).

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <set>
#include <optional>
#include <opencv2/core/mat.hpp>
#include <vector>

#include "geoposed/core/calibration.hpp"
#include "geoposed/core/gnss_fix.hpp"
#include "geoposed/core/pose_estimate.hpp"
#include "geoposed/core/time.hpp"
#include "geoposed/slam/feature_tracker.hpp"
#include "geoposed/slam/loop_closer.hpp"
#include "geoposed/slam/slam_map.hpp"
#include "geoposed/slam/vision_only_init.hpp"
#include "geoposed/slam/visual_slam_config.hpp"

namespace geoposed::slam {


/// One camera frame for SLAM.
struct SlamFrame {
  TimestampNs t_ns = 0;      ///< exposure time on the IMU clock (t_cam + timeshift)
  std::uint64_t sequence = 0;
  cv::Mat image;             ///< 8-bit grey or BGR; empty when the image could not be read
  /// The filter's camera pose T_W_C at t_ns with covariance (PoseFrame::kCamera), when the
  /// filter is initialised.
  std::optional<PoseEstimate> prior;
  /// Without a prior: the camera's attitude in a gravity-aligned frame (z up, yaw
  /// arbitrary) from the IMU alone (ImuAttitude), when there is one. Orients a
  /// vision-only map's W and seeds KLT with the frame-to-frame rotation.
  std::optional<Eigen::Quaterniond> q_G_C;
};

enum class TrackingState { kNotInitialised, kTracking, kLost };

/// A keyframe pose that (re)appeared: publish it with its revision.
struct KeyframeUpdate {
  std::uint64_t keyframe_id = 0;
  std::uint32_t revision = 0;  ///< rises each time the keyframe is re-estimated
  TimestampNs t_ns = 0;
  Pose T_W_C;
};

struct SlamFrameResult {
  TimestampNs t_ns = 0;
  TrackingState state = TrackingState::kNotInitialised;
  /// The refined camera pose (PoseSource::kSlam) when tracking; nullopt otherwise.
  /// `initialised` is false for a vision-only pose (not in W).
  std::optional<PoseEstimate> camera;
  bool keyframe = false;                 ///< this frame became a keyframe
  /// `camera` is in a vision-only map's frame (arbitrary scale and placement, z up when
  /// the IMU gave gravity): not metric, not geo-registered.
  bool vision_only = false;
  std::vector<KeyframeUpdate> keyframes; ///< keyframes refined while processing this frame
};


/// A GNSS fix as SLAM uses it: the antenna position in W (ENU at the session origin)
/// with its covariance [m^2].
struct SlamGnssFix {
  TimestampNs t_ns = 0;
  Eigen::Vector3d p_W_antenna = Eigen::Vector3d::Zero();
  Eigen::Matrix3d cov_W = Eigen::Matrix3d::Identity();

  /// The antenna sigma [m] per axis assumed for a fix whose receiver gives no covariance
  /// (no GST, no DOPs).
  static constexpr double kUnknownSigmaM = 5.0;
  /// A fix with the receiver's covariance where it has one, else kUnknownSigmaM^2 I.
  static SlamGnssFix with_covariance_or_default(TimestampNs t_ns,
                                                const Eigen::Vector3d& p_W_antenna,
                                                const std::optional<Eigen::Matrix3d>& cov_W) {
    return SlamGnssFix{t_ns, p_W_antenna,
                       cov_W ? *cov_W
                             : Eigen::Matrix3d(Eigen::Matrix3d::Identity() * kUnknownSigmaM *
                                               kUnknownSigmaM)};
  }
};

/// Wall time spent per part [s] (for summary.json; not part of the results).
struct SlamTimings {
  double front_end_s = 0;  ///< feature tracking
  double tracking_s = 0;   ///< initialisation and P3P
  double local_ba_s = 0;   ///< triangulation, local BA, culling
  double global_ba_s = 0;  ///< finish(), map resets and loop closures
  double loop_closure_s = 0;  ///< descriptors, loop detection and verification, merging
};

struct SlamStats {
  std::uint64_t frames = 0;
  std::uint64_t frames_tracked = 0;     ///< frames with a SLAM pose
  std::uint64_t frames_unusable = 0;    ///< empty, blank or wrong-size images
  std::uint64_t frames_without_prior = 0;
  std::uint64_t keyframes = 0;          ///< created, all maps
  std::uint64_t maps = 0;               ///< initialised maps (1 + resets that re-initialised)
  std::uint64_t tracking_losses = 0;    ///< tracking -> lost transitions
  std::uint64_t recoveries = 0;         ///< tracking again after a loss (a new map)
  std::uint64_t map_resets = 0;
  std::uint64_t gate_rejections = 0;    ///< poses that disagreed with the prior
  std::uint64_t points_culled = 0;
  std::uint64_t local_bas = 0;
  std::uint64_t global_bas = 0;
  std::uint64_t loop_candidates_tried = 0;  ///< old keyframes matched and verified
  std::uint64_t loop_verified = 0;          ///< passed P3P RANSAC verification
  std::uint64_t loop_closures = 0;          ///< merged and globally adjusted
  std::uint64_t loop_points_merged = 0;

  std::uint64_t vision_only_maps = 0;       ///< maps started without priors (arbitrary scale)
  std::uint64_t frames_vision_only = 0;     ///< tracked frames whose pose is vision-only
  std::uint64_t frames_rotation_only = 0;   ///< of those, before a map: rotation, centre held
  SlamTimings timings;
};

/// The SLAM object (see the top of this file). Frames must come in time order.
class VisualSlam {
 public:
  /// `camera`: the cam0 calibration (its T_cam_imu is T_C_B); `p_imu_antenna`: the
  /// GNSS lever arm in B. Throws std::invalid_argument when the camera is unusable.
  VisualSlam(const CameraCalibration& camera, const Eigen::Vector3d& p_imu_antenna,
             VisualSlamConfig config = {});

  /// One frame (image + the filter's camera pose prior).
  SlamFrameResult process(const SlamFrame& frame);
  /// A GNSS fix (may come late: after frames of later times).
  void add_gnss(const SlamGnssFix& fix);
  /// End of input: a global bundle adjustment over the current map; the keyframes it moved.
  std::vector<KeyframeUpdate> finish();

  TrackingState state() const { return state_; }
  const SlamStats& stats() const { return stats_; }
  /// Every keyframe of every map so far (retired maps and the current one), by time:
  /// their latest poses.
  std::vector<KeyframeUpdate> all_keyframes() const;
  /// Every map point of every map (retired maps' points as they were at the reset).
  std::vector<Eigen::Vector3d> all_points() const;
  const SlamMap& map() const { return map_; }

 private:
  void reset_map(std::vector<KeyframeUpdate>& updates);
  /// A frame without a prior and without a map: the vision-only start.
  void vision_only_step(const TrackedFrame& tracked, const SlamFrame& frame,
                        SlamFrameResult& result);
  void install_vision_only_map(const VisionOnlyMap& map, SlamFrameResult& result);
  PoseEstimate camera_estimate(const SlamFrame& frame, const Pose& T_W_C, bool vision_only) const;
  void start_initialisation(const TrackedFrame& tracked, const SlamFrame& frame);
  bool try_initialise(const TrackedFrame& tracked, const SlamFrame& frame,
                      SlamFrameResult& result);
  /// P3P against the map; the map points that were outliers go to `outliers`.
  std::optional<Pose> track(const TrackedFrame& tracked, std::vector<std::uint64_t>& outliers,
                            int& inliers);
  void add_keyframe(const TrackedFrame& tracked, const SlamFrame& frame, const Pose& T_W_C,
                    SlamFrameResult& result);
  void triangulate_new_points(std::uint64_t keyframe_id);
  /// After a new keyframe (the map's last): its descriptors, then loop detection; a
  /// verified loop is merged and the whole map adjusted.
  void close_loop(const TrackedFrame& tracked, const SlamFrame& frame, SlamFrameResult& result);
  /// Which adjustment: a local one (initialisation, the sliding window) or a global one
  /// (finish, a loop, a reset).
  enum class BaScope { kLocal, kGlobal };
  /// BA over the last `window` keyframes (all when window <= 0); appends the updates.
  void bundle_adjust_window(int window, const BaOptions& options, BaScope scope,
                            std::vector<KeyframeUpdate>& updates);
  void attach_gnss_anchors();
  /// exp(-|t_b - t_a| / tau): the Gauss-Markov bias's correlation between two times.
  double gnss_bias_phi(TimestampNs t_a, TimestampNs t_b) const;
  /// The biased anchors, bias states, Gauss-Markov links and first-bias prior of the
  /// free keyframes (with the newest older bias as the fixed boundary).
  void add_gnss_bias_chain(const std::set<std::uint64_t>& free_ids, BaProblem& problem) const;
  Eigen::Matrix<double, 6, 6> prior_covariance(const PoseEstimate& prior) const;
  bool passes_gate(const Pose& T_W_C, const PoseEstimate& prior) const;
  RansacConfig ransac() const;
  std::map<std::uint64_t, Eigen::Vector3d> bearings_of(const TrackedFrame& tracked) const;

  VisualSlamConfig config_;
  FeatureTracker tracker_;
  Pose T_C_B_;
  Eigen::Vector3d p_C_antenna_;
  double focal_px_;

  TrackingState state_ = TrackingState::kNotInitialised;
  SlamMap map_;
  LoopCloser loop_closer_;
  std::optional<Keyframe> init_keyframe_;  ///< the first keyframe while initialising
  VisionOnlyInitialiser vision_only_init_;
  bool map_vision_only_ = false;           ///< the current map was started without priors
  std::optional<Eigen::Quaterniond> last_q_G_C_;  ///< previous frame's IMU attitude
  std::uint64_t next_keyframe_id_ = 0;
  int lost_in_row_ = 0;
  bool was_lost_ = false;
  std::optional<Pose> last_prior_T_W_C_;  ///< previous frame's prior (rotation prediction)
  int last_keyframe_tracked_ = 0;
  std::vector<SlamGnssFix> gnss_;  ///< by time; old ones pruned
  std::vector<KeyframeUpdate> retired_keyframes_;
  /// The vision-only start's reference frames (rotation-only poses), as keyframes; the
  /// one a map starts from is its first keyframe instead.
  std::vector<KeyframeUpdate> reference_keyframes_;
  std::vector<Eigen::Vector3d> retired_points_;
  SlamStats stats_;
};

}  // namespace geoposed::slam
