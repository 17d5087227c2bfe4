#pragma once
// Replay ("simulation mode"): a recorded session through the real pipeline.
//
//   reader thread:  SessionReader (merged time order) -> Pacer(--speed) -> queue
//   fusion thread:  queue -> FusionStage -> sinks (result files, publishers)
//   slam thread:    (frame, filter camera pose) and GNSS fixes -> BoundedQueue<SlamInput>
//                   -> SlamStage -> slam sinks (camera.tum, publishers); not with --no-slam
//                   -> with slam.feedback: FeedbackSchedule -> the fusion thread applies
//                   frame t_k's pose before its first sample after t_k + D
//
// The queue applies back-pressure (push waits), so nothing is dropped, and the fusion
// stage sees the reader's order exactly: outputs do not depend on --speed or on thread
// timing. The result files are written as the fusion stage produces rows (ReplayOutputs),
// so memory does not grow with the session. `sequential` runs both stages on the
// calling thread instead (same results; used to check exactly that).

#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "geoposed/pipeline/fusion_stage.hpp"
#include "geoposed/pipeline/pipeline_config.hpp"
#include "geoposed/pipeline/slam_stage.hpp"
#include "geoposed/pipeline/status.hpp"

namespace geoposed::pipeline {

struct ReplayOptions {
  std::filesystem::path session;
  std::optional<std::filesystem::path> out;  ///< result files; none: nothing written
  double speed = 0;                          ///< <= 0 or inf: as fast as possible
  bool slam = true;                          ///< visual refinement requested
  /// SLAM's poses back into the filter (`slam:` of --config): applied at t_k + D of
  /// sensor time, the fusion stage waiting for SLAM there (deterministic at any speed).
  SlamFeedbackConfig slam_feedback;
  bool sequential = false;
  std::size_t queue_capacity = 1024;
  std::function<void(fusion::EstimatorConfig&)> tune;
  /// From --config: calibration blocks and values the session lacks (the session's
  /// win, see merge_calibration), and the origin when the session has none.
  SessionCalibration config_calibration;
  std::optional<Geodetic> config_origin;
  std::vector<PoseSink*> extra_sinks;  ///< e.g. the socket publisher; called on the fusion thread
  /// SLAM's outputs (SLAM camera poses, keyframe revisions), e.g. the socket publisher;
  /// called on the SLAM thread (the fusion thread with `sequential`).
  std::vector<SlamSink*> extra_slam_sinks;
  std::size_t slam_queue_capacity = 64;  ///< frames and fixes waiting for SLAM
  bool pose_at_imu = false;            ///< FusionStageConfig::pose_at_imu
  double pose_rate_hz = 0;             ///< FusionStageConfig::pose_rate_hz
  /// --fusion-trace: a FusionTrace row per GNSS fix written here (none: off).
  std::optional<std::filesystem::path> fusion_trace;
  /// Called on the reader thread with each sample just before it enters the queue (after
  /// pacing): where a live driver would hand it over. For latency tracing; must be cheap.
  std::function<void(const Sample&)> on_enqueue;
  /// When set and true, reading stops as at the end of the session (SIGTERM): what was
  /// read is processed and the result files are written.
  /// A pacing wait (--speed) also ends early when it turns true.
  const std::atomic<bool>* stop = nullptr;
  /// Warnings for the log: the session layout's notes (unknown keys, ...), jumps of the
  /// session clock longer than kMaxPacedGap (a paced replay does not wait them out; the
  /// first few are reported, all counted), result rows written out of order. Called on
  /// one thread at a time: the calling thread before and after reading, the reader
  /// thread while it reads.
  std::function<void(const std::string&)> warn;
  /// When set, kept up to date by the thread that runs the fusion stage (after every
  /// sample, and at the end): what status reports are made of, as LivePipeline::stats()
  /// is for `run`.
  StatusBoard* status = nullptr;
};

struct StageTiming {
  std::string name;
  double busy_s = 0;  ///< time spent working (not waiting on a queue)
};

struct ReplayResult {
  Geodetic origin;
  OriginSource origin_source = OriginSource::kSession;
  bool origin_known = false;
  double session_duration_s = 0;
  double wall_time_s = 0;
  FusionStageStats stats;
  /// Session-clock jumps longer than kMaxPacedGap (counted whatever the speed).
  std::uint64_t pacing_gaps_skipped = 0;
  /// Result rows that came later than ReplayOutputs' window (written out of time order).
  std::uint64_t output_rows_late = 0;
  std::vector<StageTiming> timings;
  bool slam_ran = false;
  SlamStageStats slam;
  FeedbackCounters feedback;  ///< with slam_feedback.enabled
  std::string summary_json;  ///< what summary.json holds
};

/// Runs the replay. Throws InputError when the session cannot be used.
ReplayResult run_replay(const ReplayOptions& options);

}  // namespace geoposed::pipeline
