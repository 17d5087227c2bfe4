#pragma once
// FusionStage: everything between the merged sample stream and the pose outputs.
//
// It owns the NMEA epoch assembler (sentences -> GNSS fixes) and the estimator, feeds
// them every sample in the order given, and reports what comes out to a PoseSink:
// before the filter is initialised, the body's GNSS-only position and velocity at every
// usable fix (on_position_estimate); once initialised,
// the fused body pose at every camera frame time and at every GNSS fix (and, with
// FusionStageConfig::pose_at_imu, at every IMU sample; with pose_rate_hz, on a regular
// grid), the camera pose for every
// frame, and each GNSS fix. A plain single-threaded object: the same
// samples in the same order give the same outputs, whatever thread runs it and however
// fast; the pipeline guarantees that order (one producer, FIFO queue).

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "geoposed/core/gnss_fix.hpp"
#include "geoposed/core/pose_estimate.hpp"
#include "geoposed/core/samples.hpp"
#include "geoposed/core/session.hpp"
#include "geoposed/drivers/nmea/epoch_assembler.hpp"
#include "geoposed/fusion/estimator.hpp"

namespace geoposed::pipeline {

/// Receives the stage's outputs, in the order they are produced (live order: GNSS fix
/// rows come late, after camera and IMU rows of later times).
class PoseSink {
 public:
  virtual ~PoseSink() = default;
  /// A fused body pose T_W_B, with the filter state it came from (velocity, biases and
  /// the full 15x15 error-state covariance).
  virtual void on_filter_pose(const PoseEstimate& body, const fusion::FilterState& state) = 0;
  /// The camera pose T_W_C of frame `frame`, with the body covariance carried to C (first
  /// order). Its time is the instant of exposure on the session (IMU) clock,
  /// t_cam + timeshift_cam_imu; frame.t_ns is the frame's own stamp.
  virtual void on_camera_pose(const CameraFrame& frame, const PoseEstimate& camera) = 0;
  /// A completed GNSS fix; `p_W_antenna` is set when it has a position.
  virtual void on_gnss_fix(const GnssFix& fix,
                           const std::optional<Eigen::Vector3d>& p_W_antenna) = 0;
  /// Before the filter is initialised: the body's position and velocity from GNSS alone
  /// (PoseEstimate::orientation_valid false), at every usable fix from the first on
  /// (issue 11, "no silent gaps"). Ignored unless a sink wants it.
  virtual void on_position_estimate(const PoseEstimate& body) { (void)body; }

  /// While the filter has no pose (not initialised: e.g. no GNSS yet), each camera frame
  /// (exposed at t_imu on the session clock) and each IMU sample, for SLAM's vision-only
  /// start. Nothing once the filter is initialised.
  virtual void on_unposed_frame(const CameraFrame& frame, TimestampNs t_imu) {
    (void)frame;
    (void)t_imu;
  }
  virtual void on_unposed_imu(const ImuSample& imu) { (void)imu; }
};

/// Where the world frame's origin came from.
enum class OriginSource { kSession, kFirstFix, kConfig };

/// "session", "first_gnss_fix", "config" (summary.json's origin_source).
const char* to_string(OriginSource source);

struct FusionStageConfig {
  SessionCalibration calibration;
  std::optional<Geodetic> origin;  ///< session origin; else the first valid fix sets it
  OriginSource origin_source = OriginSource::kSession;  ///< where `origin` came from
  drivers::nmea::EpochAssemblerConfig nmea;
  /// Applied on top of EstimatorConfig::from_calibration (tuning hook for --config).
  std::function<void(fusion::EstimatorConfig&)> tune;
  /// Also report the body pose at every IMU sample once the filter is initialised (the
  /// live, causal estimate at the newest sample: what a low-latency client wants).
  /// `geoposed run` always sets it (its live POSE stream); replay with --imu-poses.
  /// The poses at GNSS fixes are still reported (late, for filter.tum); a live sink
  /// drops those from its stream (PublishingSink: strictly increasing times).
  bool pose_at_imu = false;
  /// Also report the body pose at this rate on the session clock (0: off): at the first
  /// IMU sample at or after each multiple of 1/rate. Gives rows where there are neither
  /// camera frames nor GNSS fixes (an outage without images), e.g. for `bench`.
  double pose_rate_hz = 0;
  /// Called after each completed GNSS fix was given to the estimator (replay's
  /// --fusion-trace: the yaw sources side by side). Not called before the origin is known.
  std::function<void(const GnssFix&, const fusion::Estimator&)> on_fix_trace;
};

/// How late an output can reach the sink: every row of one kind (filter poses, camera
/// poses, GNSS fixes) comes at most this much before the newest row of that kind given
/// so far. Filter poses at GNSS fixes are computed from the estimator's history, so the
/// bound follows from its length: twice the time the history spans at the nominal IMU
/// rate (an IMU up to half as fast as nominal still fits), plus 1 s for the NMEA epoch
/// completion and state_at's extrapolation of camera poses. For ReplayOutputs.
DurationNs output_reorder_window_ns(const FusionStageConfig& config);

/// What the stage did, for summary.json.
struct FusionStageStats {
  std::uint64_t imu_samples = 0;
  std::uint64_t imu_before_origin = 0;  ///< IMU samples before the world frame was known
  std::uint64_t mag_samples = 0;
  std::uint64_t nmea_sentences = 0;
  std::uint64_t pps_edges = 0;
  std::uint64_t gnss_fixes = 0;  ///< completed epochs
  std::uint64_t gnss_fixes_with_position = 0;
  std::uint64_t frames = 0;        ///< camera frames seen
  std::uint64_t frames_posed = 0;  ///< frames with a camera pose (filter initialised)
  std::uint64_t filter_poses = 0;
  std::uint64_t position_estimates = 0;  ///< position/velocity-only, before initialisation
};

class FusionStage {
 public:
  FusionStage(FusionStageConfig config, PoseSink& sink);

  /// One sample of the merged stream. Ground truth samples are ignored.
  void process(const Sample& sample);
  /// End of input: completes the last GNSS epoch.
  void finish();
  /// A delayed pose measurement (SLAM feedback) for the estimator; ignored before the
  /// origin is known (the estimator counts what it cannot use).
  void add_pose(const fusion::PoseMeasurement& m);
  /// T_B_C of cam0 (identity without one).
  const Pose& T_B_C() const { return T_B_C_; }

  const FusionStageStats& stats() const { return stats_; }
  /// The world origin, once known.
  const std::optional<Geodetic>& origin() const { return origin_; }
  OriginSource origin_source() const { return origin_source_; }
  /// The estimator, once the origin is known.
  const fusion::Estimator* estimator() const { return estimator_.get(); }
  const drivers::nmea::EpochAssembler& nmea() const { return nmea_; }

 private:
  void on_fix(const GnssFix& fix);
  void start_estimator(const Geodetic& origin);
  void emit_filter_pose(TimestampNs t);
  bool on_pose_grid(TimestampNs t);

  FusionStageConfig config_;
  PoseSink& sink_;
  drivers::nmea::EpochAssembler nmea_;
  std::unique_ptr<fusion::Estimator> estimator_;
  std::optional<Geodetic> origin_;
  OriginSource origin_source_ = OriginSource::kSession;
  std::optional<EnuFrame> world_;
  Pose T_B_C_;
  DurationNs timeshift_cam_imu_ns_ = 0;
  DurationNs pose_period_ns_ = 0;      // from pose_rate_hz; 0: no grid
  TimestampNs next_grid_pose_ns_ = 0;  // the next grid time to report at
  std::vector<GnssFix> fixes_;         // scratch
  FusionStageStats stats_;
};

}  // namespace geoposed::pipeline
