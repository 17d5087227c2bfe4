#pragma once
// V4l2Camera: a V4L2 camera that stays usable across unplug and replug. A plain,
// single-threaded object driven by step(), on an injected clock: V4l2CameraDriver calls
// it in its thread on CLOCK_MONOTONIC; tests call it on a fake clock (no sleeps).
//
// States: closed -> (open succeeds) open -> (ENODEV, POLLERR/POLLHUP, ...) lost -> reopen.
// A failed open is retried after a backoff that starts at `min_backoff_ns` and doubles up
// to `max_backoff_ns` (1 s by default, so a camera plugged back is open again within
// about a second); the first retry after a loss waits `min_backoff_ns`. Each state
// change is logged once. The stream's counters (V4l2StreamStats) run on across reopens,
// as do the frame times (strictly increasing over the camera's life) and the frame index.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "geoposed/core/time.hpp"
#include "geoposed/drivers/v4l2/stream.hpp"

namespace geoposed::drivers {

struct V4l2CameraConfig {
  V4l2StreamConfig stream;
  std::string label = "cam0";  ///< names the camera in log lines
  DurationNs min_backoff_ns = 100'000'000;
  DurationNs max_backoff_ns = kNanosecondsPerSecond;
  int poll_timeout_ms = 100;
};

struct V4l2CameraStats {
  V4l2StreamStats stream;
  std::uint64_t opens = 0, open_failures = 0;
  std::uint64_t disconnects = 0;  ///< losses of an open device (unplug, driver error)
  std::optional<TimestampNs> last_open_ns, last_lost_ns;
};

/// A delivered frame with its index over the camera's life (0-based, across reopens).
struct CameraFrameOut {
  CameraCapture capture;
  std::uint64_t index = 0;
};

class V4l2Camera {
 public:
  enum class State { kClosed, kOpen, kLost, kCannotOpen };
  using Clock = std::function<TimestampNs()>;  ///< CLOCK_MONOTONIC, or a test's
  using FrameCallback = std::function<void(const CameraFrameOut&)>;
  using StateCallback = std::function<void(State, const std::string& detail)>;

  /// `on_state` (optional) is told each change of state with its detail; by default
  /// changes go to the log (spdlog).
  V4l2Camera(V4l2Syscalls& sys, V4l2CameraConfig config, Clock clock, FrameCallback on_frame,
             StateCallback on_state = {});

  /// One step: opens the device when it is due, else waits up to poll_timeout_ms for a
  /// frame and delivers it. Returns the time until which there is nothing to do (a
  /// backoff; the caller may sleep until then), or nullopt.
  std::optional<TimestampNs> step();
  /// Closes the device (the driver's stop).
  void close();

  State state() const { return state_; }
  V4l2CameraStats stats() const;
  const V4l2StreamInfo& info() const { return stream_.info(); }

 private:
  void set_state(State s, const std::string& detail);

  V4l2CameraConfig config_;
  V4l2Stream stream_;
  Clock clock_;
  FrameCallback on_frame_;
  StateCallback on_state_;
  State state_ = State::kClosed;
  TimestampNs next_open_ns_ = 0;
  DurationNs backoff_ns_;
  std::uint64_t index_ = 0;
  std::uint64_t logged_bad_frames_ = 0;
  V4l2CameraStats stats_;
};

}  // namespace geoposed::drivers
