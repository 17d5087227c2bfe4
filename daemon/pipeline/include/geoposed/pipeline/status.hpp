#pragma once
// PipelineStatus: what the pipeline has done so far, the counters every status report
// (geoposectl status, sd_notify STATUS=) is made of. One type for replay and run, so
// that both report from the same source: LivePipeline::stats() returns one, and replay
// keeps one up to date on a StatusBoard (ReplayOptions::status).

#include <array>
#include <cstddef>
#include <cstdint>
#include <mutex>

#include "geoposed/fusion/mag_calibration.hpp"
#include "geoposed/pipeline/fusion_stage.hpp"
#include "geoposed/pipeline/slam_stage.hpp"

namespace geoposed::pipeline {

/// Kinds of samples a source offers, the index of PipelineStatus::offered/dropped.
enum SampleKind : std::size_t {
  kImuSample = 0,
  kMagSample = 1,
  kNmeaSample = 2,
  kPpsSample = 3,
  kCameraSample = 4
};
inline constexpr std::size_t kSampleKinds = 5;

struct PipelineStatus {
  FusionStageStats stage;
  /// Samples offered by the source and dropped (queue full), by SampleKind. Replay
  /// drops nothing: offered is what the stage processed.
  std::array<std::uint64_t, kSampleKinds> offered{}, dropped{};
  std::uint64_t nmea_rejected = 0;  ///< sentences the NMEA parser rejected
  std::size_t queued = 0;
  bool origin_known = false;
  bool filter_initialised = false;
  /// The estimator's online magnetometer calibration, when it calibrates (mag.calibrate).
  std::optional<fusion::MagCalibration> mag_calibration;
  /// SLAM's state, when SLAM runs (kept by its own thread: replay's on the StatusBoard,
  /// StatusBoard::update_slam; run's in LivePipeline, with the frames its queue dropped).
  std::optional<SlamStageStatus> slam;
};

/// The stage's part of a status: its counters, origin, filter state, NMEA rejections.
/// `offered` is set to what the stage processed, `dropped` to zero.
PipelineStatus status_of(const FusionStage& stage);

/// A PipelineStatus shared between the thread that runs the stage (update) and readers
/// (snapshot). Cheap: one lock and a copy of a few counters.
class StatusBoard {
 public:
  void update(const PipelineStatus& status) {
    std::lock_guard lock(mutex_);
    status_ = status;
  }
  /// The SLAM part, from the thread that runs SLAM (update() keeps it).
  void update_slam(const SlamStageStatus& slam) {
    std::lock_guard lock(mutex_);
    slam_ = slam;
  }
  PipelineStatus snapshot() const {
    std::lock_guard lock(mutex_);
    PipelineStatus s = status_;
    if (slam_) s.slam = slam_;
    return s;
  }

 private:
  mutable std::mutex mutex_;
  PipelineStatus status_;
  std::optional<SlamStageStatus> slam_;
};

}  // namespace geoposed::pipeline
