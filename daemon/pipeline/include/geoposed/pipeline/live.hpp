#pragma once
// LivePipeline: the live service's half of the pipeline (`geoposed run`).
//
//   driver threads (GNSS, PPS, IMU, magnetometer, camera) --offer()--> BoundedQueue<Sample>
//   fusion thread:  queue -> FusionStage -> sinks (the publisher)
//
// The same FusionStage and sinks as replay; only the source differs. Drivers offer()
// with try_push: a full queue drops the sample (counted per kind) instead of stalling a
// device read loop. The fusion thread calls `on_progress` after each sample and, when
// no sample came, every `idle_progress` (it is alive and waiting, not hung): the
// systemd watchdog is fed from there, so a hung estimator stops it. stop() closes the
// queue, lets the fusion thread drain what is queued, completes the last GNSS epoch and
// joins.

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "geoposed/pipeline/bounded_queue.hpp"
#include "geoposed/pipeline/fanout_sink.hpp"
#include "geoposed/pipeline/fusion_stage.hpp"
#include "geoposed/pipeline/status.hpp"

namespace geoposed::pipeline {

struct LiveOptions {
  FusionStageConfig stage;
  std::size_t queue_capacity = 4096;
  std::vector<PoseSink*> sinks;       ///< called on the fusion thread
  std::function<void()> on_progress;  ///< fusion thread: after each sample, and when idle
  std::chrono::milliseconds idle_progress{500};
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
  /// Drains, finishes the stage, joins. Idempotent.
  void stop();

  LiveStats stats() const;
  using Kind = SampleKind;
  static constexpr Kind kImu = kImuSample, kMag = kMagSample, kNmea = kNmeaSample,
                        kPps = kPpsSample, kCamera = kCameraSample;

 private:
  void run();

  LiveOptions options_;
  FanoutSink fanout_;
  BoundedQueue<Sample> queue_;
  mutable std::mutex mutex_;  // guards stage_ (fusion thread) against stats()
  FusionStage stage_;
  std::array<std::uint64_t, kSampleKinds> offered_{}, dropped_{};  // under counters_mutex_
  mutable std::mutex counters_mutex_;
  std::thread thread_;
  bool stopped_ = false;
};

}  // namespace geoposed::pipeline
