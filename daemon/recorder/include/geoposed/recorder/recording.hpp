#pragma once
// Recording: a SessionRecorder on its own writer thread, fed by the live drivers.
//
//   driver threads --offer()--> BoundedQueue<Item> --> writer thread: SessionRecorder
//
// offer() never waits (a device read loop must not stall on a slow disk): a full queue
// drops the sample, counted per stream. The writer thread wakes at least every
// `wake_period` to let the recorder flush on time when nothing arrives. The first write
// error stops the recording: the thread logs it, stops writing, and failed() turns true
// (the command exits non-zero; samples offered after it are refused, not counted as
// drops). stop() lets the thread write what is queued, then closes the session (a clean
// close: every row flushed) and joins. Idempotent.

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <opencv2/core/mat.hpp>
#include <string>
#include <thread>

#include "geoposed/pipeline/bounded_queue.hpp"
#include "geoposed/recorder/session_recorder.hpp"

namespace geoposed::recorder {

struct RecordingOptions {
  std::size_t queue_capacity = 8192;  ///< samples (images included) waiting for the disk
  std::chrono::milliseconds wake_period{100};
  std::function<TimestampNs()> clock;  ///< the writer thread's `now`; empty: CLOCK_MONOTONIC
};

struct RecordingStats {
  RecorderCounts counts;
  std::array<std::uint64_t, std::size(kAllStreams)> offered{}, dropped{};  ///< by StreamId
  RecordedOrigin origin_source = RecordedOrigin::kNone;
  std::optional<Geodetic> origin;
  std::string error;  ///< the write error that stopped the recording; empty: none
};

class Recording {
 public:
  explicit Recording(std::unique_ptr<SessionRecorder> recorder, RecordingOptions options = {});
  ~Recording();  ///< stop()
  Recording(const Recording&) = delete;
  Recording& operator=(const Recording&) = delete;

  void start();
  /// Any thread, never waits.
  bool offer(Sample sample);
  bool offer(const CameraFrame& frame, const cv::Mat& image);
  /// Writes what is queued, closes the session, joins. Returns false when a write failed.
  bool stop();

  bool failed() const { return failed_.load(); }
  RecordingStats stats() const;

 private:
  struct Item {
    Sample sample;
    cv::Mat image;
  };
  bool push(Item item);
  void run();
  void write(const Item& item, TimestampNs now);

  std::unique_ptr<SessionRecorder> recorder_;  // the writer thread's (under mutex_ for stats)
  RecordingOptions options_;
  pipeline::BoundedQueue<Item> queue_;
  mutable std::mutex mutex_;  // guards recorder_'s counters against stats()
  mutable std::mutex counters_mutex_;
  std::array<std::uint64_t, std::size(kAllStreams)> offered_{}, dropped_{};
  std::atomic<bool> failed_{false};
  std::thread thread_;
  bool started_ = false, stopped_ = false;
};

}  // namespace geoposed::recorder
