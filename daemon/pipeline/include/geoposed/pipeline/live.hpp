#pragma once
// LivePipeline: the live service's half of the pipeline (`geoposed run`).
//
//   driver threads (GNSS, PPS, IMU, magnetometer, camera) --offer()--> BoundedQueue (samples,
//                   a camera frame with its decoded image)
//   fusion thread:  queue -> FusionStage -> sinks (the publisher)
//                   -> with SLAM (LiveOptions::slam): each frame with the filter's camera
//                   pose and its image, GNSS fixes, unposed IMU samples -> try_push into
//                   BoundedQueue<SlamInput> (at most LiveSlamOptions::queue_frames frames
//                   waiting: a frame that finds them there is dropped and counted)
//   slam thread:    queue -> SlamStage -> slam sinks (the publisher: CAMERA_POSE of source
//                   SLAM, KEYFRAME revisions); with feedback: FeedbackSchedule (kDropLate)
//                   -> the fusion thread applies what SLAM posted, never waits for it
//
// The same FusionStage and sinks as replay; only the source differs. Drivers offer()
// with try_push: a full queue drops the sample (counted per kind) instead of stalling a
// device read loop. The fusion thread calls `on_progress` after each sample and, when
// no sample came, every `idle_progress` (it is alive and waiting, not hung): the
// systemd watchdog is fed from there, so a hung estimator stops it. stop() closes the
// queue, lets the fusion thread drain what is queued, completes the last GNSS epoch and
// joins; then SLAM's queue is closed, the SLAM thread processes the few frames still
// queued and is joined (no end-of-run global bundle adjustment: that is replay's).
//
// SLAM never holds up fusion: the fusion thread only try_pushes to it, and the feedback
// it takes back is what SLAM has posted by then (FeedbackSchedule::Policy::kDropLate).
// A SLAM that throws is stopped (logged through `warn`, state "failed"); fusion goes on.

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "geoposed/pipeline/bounded_queue.hpp"
#include "geoposed/pipeline/fanout_sink.hpp"
#include "geoposed/pipeline/fusion_stage.hpp"
#include "geoposed/pipeline/slam_feedback.hpp"
#include "geoposed/pipeline/slam_stage.hpp"
#include "geoposed/pipeline/status.hpp"

namespace geoposed::pipeline {

/// SLAM on its own thread (LiveOptions::slam).
struct LiveSlamOptions {
  /// Frames waiting for SLAM at most (the latency SLAM may fall behind by: at 10 Hz,
  /// 8 frames are 0.8 s); a frame that finds this many is dropped and counted.
  std::size_t queue_frames = 8;
  /// GNSS fixes and IMU samples (before the filter is initialised) waiting, beside frames.
  std::size_t queue_inputs = 4096;
  /// Frames without a filter pose start a vision-only map (a setup without GNSS), as in
  /// replay (SlamStage).
  bool vision_only_start = false;
  SlamFeedbackConfig feedback;   ///< SLAM's poses into the filter (`slam:` section)
  std::vector<SlamSink*> sinks;  ///< called on the SLAM thread
  /// SLAM's warnings (images skipped, frames dropped: rate-limited; SLAM failed). Called on
  /// the SLAM or the fusion thread.
  std::function<void(const std::string&)> warn;
  /// Test hook: called on the SLAM thread before each input is processed (make SLAM slow).
  std::function<void(const SlamInput&)> before_input;
};

struct LiveOptions {
  FusionStageConfig stage;
  std::size_t queue_capacity = 4096;
  std::vector<PoseSink*> sinks;       ///< called on the fusion thread
  std::function<void()> on_progress;  ///< fusion thread: after each sample, and when idle
  std::chrono::milliseconds idle_progress{500};
  /// SLAM on camera frames (needs stage.calibration.cam0: without one SLAM is not run,
  /// said through slam->warn); none: fusion only.
  std::optional<LiveSlamOptions> slam;
};

/// A snapshot of the pipeline's counters (taken under a lock; cheap): the PipelineStatus
/// replay reports too, with what the drivers offered and the queue dropped.
using LiveStats = PipelineStatus;

class LivePipeline {
 public:
  explicit LivePipeline(LiveOptions options);
  ~LivePipeline();  ///< stop()
  LivePipeline(const LivePipeline&) = delete;
  LivePipeline& operator=(const LivePipeline&) = delete;

  void start();
  /// Any thread, never waits: queues the sample, or drops and counts it when full.
  bool offer(Sample sample);
  /// A camera frame with its decoded image (8-bit grey), for SLAM; as offer(Sample).
  bool offer(CameraFrame frame, FrameImagePtr image);
  /// SLAM runs (configured, and cam0 calibrated).
  bool slam_running() const { return slam_ != nullptr; }
  /// Drains, finishes the stage, joins. Idempotent.
  void stop();

  LiveStats stats() const;
  /// SLAM feedback's counters (fed, late, ...), when it is on.
  std::optional<FeedbackCounters> feedback_counters() const;
  struct Slam;  ///< SLAM's side (live.cpp)
  using Kind = SampleKind;
  static constexpr Kind kImu = kImuSample, kMag = kMagSample, kNmea = kNmeaSample,
                        kPps = kPpsSample, kCamera = kCameraSample;

 private:
  struct Item {
    Sample sample;
    FrameImagePtr image;
  };
  void run();
  bool push(Item item);

  LiveOptions options_;
  std::unique_ptr<Slam> slam_;  // before the stage: the stage's sinks feed it
  FanoutSink fanout_;
  BoundedQueue<Item> queue_;
  mutable std::mutex mutex_;  // guards stage_ (fusion thread) against stats()
  FusionStage stage_;
  std::array<std::uint64_t, kSampleKinds> offered_{}, dropped_{};  // under counters_mutex_
  mutable std::mutex counters_mutex_;
  std::thread thread_;
  bool stopped_ = false;
};

}  // namespace geoposed::pipeline
