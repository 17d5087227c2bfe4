#pragma once
// SLAM feedback (issue 12): SLAM's camera pose of frame t_k goes back into the filter as a
// delayed measurement (fusion::Estimator::add_pose, NIS-gated), scheduled in sensor time so
// that a replay stays deterministic (docs/slam.md, "Feedback").
//
//   fusion thread:  frame t_k -> SLAM (expect(t_k))     ... before a sample of time t > t_k + D:
//                   take_due(t) -> add_pose(...)
//   SLAM thread:    frame t_k done -> post(t_k, measurement or none)
//
// Replay (Policy::kWait): take_due waits until SLAM has posted every frame due by t, so the
// filter sees each measurement at the same point of the sample stream whatever the threads
// and --speed do; --sequential (SLAM inline) gives the same result. Live
// (Policy::kDropLate): a posted result is taken as soon as it is there, one that is not there
// by t_k + D is dropped and counted (`late`), never waited for.
//
// What is fed (SlamFeedbackMode): the SLAM camera's orientation only (default), or its pose;
// either with the filter's own camera covariance added to the measurement's (the
// information SLAM's pose shares with the filter: docs/slam.md).

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "geoposed/core/pose.hpp"
#include "geoposed/core/pose_estimate.hpp"
#include "geoposed/core/time.hpp"
#include "geoposed/fusion/pose_update.hpp"

namespace geoposed::pipeline {

enum class SlamFeedbackMode {
  kOrientation,  ///< q_WC only: the map's attitude; its position is GNSS's again
  kPose,         ///< p_WC and q_WC
};
/// "orientation", "pose".
const char* to_string(SlamFeedbackMode mode);
std::optional<SlamFeedbackMode> slam_feedback_mode_from_string(const std::string& name);

/// The `slam:` section's feedback keys (pipeline_config.hpp).
struct SlamFeedbackConfig {
  bool enabled = false;
  SlamFeedbackMode mode = SlamFeedbackMode::kOrientation;
  /// D: the result for frame t_k is applied at sensor time t_k + D (must be below the
  /// estimator's history_s, or the measurement is too old when it is applied).
  DurationNs delay_ns = 500'000'000;
  /// At most one SLAM pose per period is fed (consecutive frames' poses come from the
  /// same map: their errors are one error, not independent ones).
  DurationNs period_ns = 1'000'000'000;
  double orientation_sigma_rad = std::numbers::pi / 180.0;  ///< 1 deg
  double position_sigma_m = 0.05;  ///< kPose only
  /// The share of the filter's camera covariance at t_k (the prior SLAM was given) added
  /// to the measurement covariance: what SLAM's pose repeats of the filter's own.
  double prior_share = 1.0;
};

/// The measurement of SLAM's camera pose `slam_camera` (T_W_C) with the filter's camera
/// pose `filter_camera` that SLAM had as its prior; T_B_C is cam0's extrinsics.
fusion::PoseMeasurement feedback_measurement(const SlamFeedbackConfig& config, const Pose& T_B_C,
                                             const PoseEstimate& filter_camera,
                                             const PoseEstimate& slam_camera);

struct FeedbackCounters {
  std::uint64_t frames = 0;         ///< frames handed to SLAM while feedback was on
  std::uint64_t measurements = 0;   ///< SLAM poses given to the filter
  std::uint64_t no_slam_pose = 0;   ///< frames SLAM did not track (nothing to feed)
  std::uint64_t skipped_period = 0; ///< tracked, not fed: one was fed less than a period before
  std::uint64_t late = 0;           ///< kDropLate: not there by t_k + D, dropped
  std::uint64_t pending_at_end = 0; ///< due after the last sample (never applied)
};

/// The hand-over of SLAM results to the fusion thread, in sensor time (see the top).
/// Thread-safe: expect/take_due on the fusion thread, post on the SLAM thread.
/// Invariant: posts come in the order of the expects (SLAM's single FIFO).
class FeedbackSchedule {
 public:
  enum class Policy { kWait, kDropLate };
  FeedbackSchedule(DurationNs delay_ns, Policy policy);

  /// Frame exposed at t_k was handed to SLAM (before it can be posted).
  void expect(TimestampNs t_k);
  /// The newest expected frame t_k did not reach SLAM after all (live: SLAM's queue was
  /// full): forgotten, as if never expected. Call it on the thread that expects, before
  /// the next expect; false (nothing changed) when t_k is not the newest unposted frame.
  bool withdraw(TimestampNs t_k);
  /// SLAM finished frame t_k: its measurement, or none (not tracked; `skipped`: tracked
  /// but not fed, SlamFeedbackConfig::period_ns). Throws std::logic_error when t_k is not
  /// the oldest frame still expected (order broken).
  void post(TimestampNs t_k, std::optional<fusion::PoseMeasurement> m, bool skipped = false);
  /// Appends to `out`, in frame order, the measurements of every frame with
  /// t_k + delay < t (kWait: waiting for SLAM to post them, unless closed; kDropLate: the
  /// ones not posted are dropped and counted) and, with kDropLate, any posted earlier.
  void take_due(TimestampNs t, std::vector<fusion::PoseMeasurement>& out);
  /// No more posts (SLAM ended or failed): take_due stops waiting.
  void close();
  /// End of input: the frames still expected count as pending_at_end and are dropped;
  /// later posts are ignored (as after close()).
  void finish();
  FeedbackCounters counters() const;

 private:
  struct Entry {
    TimestampNs t_k = 0;
    bool posted = false;
    bool skipped = false;
    std::optional<fusion::PoseMeasurement> m;
  };
  void take_front(std::vector<fusion::PoseMeasurement>& out);  // locked, front posted

  const DurationNs delay_ns_;
  const Policy policy_;
  mutable std::mutex mutex_;
  std::condition_variable posted_cv_;
  std::deque<Entry> entries_;       // by t_k (expect order)
  std::size_t posted_ = 0;          // entries_[0, posted_) are posted
  std::uint64_t dropped_unposted_ = 0;  // kDropLate: dropped before SLAM posted them
  bool closed_ = false;
  FeedbackCounters counters_;
};

}  // namespace geoposed::pipeline
