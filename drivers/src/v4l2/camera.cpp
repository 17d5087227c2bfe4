#include "geoposed/drivers/v4l2/camera.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>

namespace geoposed::drivers {
namespace {
constexpr std::uint64_t kLoggedBadFrames = 5;  // then only counted
}

V4l2Camera::V4l2Camera(V4l2Syscalls& sys, V4l2CameraConfig config, Clock clock,
                       FrameCallback on_frame, StateCallback on_state)
    : config_(std::move(config)),
      stream_(sys, config_.stream),
      clock_(std::move(clock)),
      on_frame_(std::move(on_frame)),
      on_state_(std::move(on_state)),
      backoff_ns_(config_.min_backoff_ns) {}

void V4l2Camera::set_state(State s, const std::string& detail) {
  if (s == state_) return;  // once per change
  state_ = s;
  if (on_state_) {
    on_state_(s, detail);
    return;
  }
  const std::string& path = config_.stream.path;
  switch (s) {
    case State::kOpen:
      spdlog::info("{}: {} open ({})", config_.label, path, detail);
      break;
    case State::kLost:
      spdlog::warn("{}: lost ({}), reconnecting", config_.label, detail);
      break;
    case State::kCannotOpen:
      spdlog::warn("{}: cannot open: {}; retrying", config_.label, detail);
      break;
    case State::kClosed:
      spdlog::info("{}: {} closed", config_.label, path);
      break;
  }
}

std::optional<TimestampNs> V4l2Camera::step() {
  if (!stream_.is_open()) {
    const TimestampNs now = clock_();
    if (now < next_open_ns_) return next_open_ns_;
    std::string error;
    if (!stream_.open(error)) {
      ++stats_.open_failures;
      next_open_ns_ = now + backoff_ns_;
      backoff_ns_ = std::min(backoff_ns_ * 2, config_.max_backoff_ns);
      set_state(State::kCannotOpen, error);
      return next_open_ns_;
    }
    ++stats_.opens;
    stats_.last_open_ns = now;
    backoff_ns_ = config_.min_backoff_ns;
    set_state(State::kOpen, stream_.info().describe());
  }
  CameraFrameOut out;
  std::string error;
  const std::uint64_t bad_before = stream_.stats().bad_frames;
  const V4l2Stream::Next r = stream_.next(config_.poll_timeout_ms, clock_, out.capture, error);
  if (stream_.stats().bad_frames > bad_before && logged_bad_frames_ < kLoggedBadFrames) {
    ++logged_bad_frames_;
    spdlog::warn("{}: frame dropped: {}{}", config_.label, stream_.last_bad_frame(),
                 logged_bad_frames_ == kLoggedBadFrames ? " (further ones only counted)" : "");
  }
  if (r == V4l2Stream::Next::kFrame) {
    out.index = index_++;
    if (on_frame_) on_frame_(out);
  } else if (r == V4l2Stream::Next::kLost) {
    stream_.close();
    const TimestampNs now = clock_();
    ++stats_.disconnects;
    stats_.last_lost_ns = now;
    next_open_ns_ = now + config_.min_backoff_ns;
    backoff_ns_ = std::min(config_.min_backoff_ns * 2, config_.max_backoff_ns);
    set_state(State::kLost, error);
    return next_open_ns_;
  }
  return std::nullopt;
}

void V4l2Camera::close() {
  stream_.close();
  set_state(State::kClosed, "");
}

V4l2CameraStats V4l2Camera::stats() const {
  V4l2CameraStats s = stats_;
  s.stream = stream_.stats();
  return s;
}

}  // namespace geoposed::drivers
