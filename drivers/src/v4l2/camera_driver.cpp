#include "geoposed/drivers/v4l2/camera_driver.hpp"

#include <chrono>

namespace geoposed::drivers {

V4l2CameraDriver::V4l2CameraDriver(V4l2CameraConfig config, V4l2Camera::FrameCallback on_frame,
                                   V4l2Syscalls& sys)
    : camera_(sys, std::move(config), [] { return monotonic_now(); }, std::move(on_frame)) {}

V4l2CameraDriver::~V4l2CameraDriver() { stop(); }

void V4l2CameraDriver::start() {
  stopping_ = false;
  thread_ = std::thread([this] { loop(); });
}

void V4l2CameraDriver::stop() {
  {
    std::lock_guard lock(stop_mutex_);
    stopping_ = true;
  }
  stop_cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

V4l2CameraStats V4l2CameraDriver::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

void V4l2CameraDriver::loop() {
  while (!stopping_) {
    const std::optional<TimestampNs> until = camera_.step();
    {
      std::lock_guard lock(mutex_);
      stats_ = camera_.stats();
    }
    state_ = camera_.state();
    if (until) {
      const DurationNs wait = *until - monotonic_now();
      if (wait > 0) {
        std::unique_lock lock(stop_mutex_);
        stop_cv_.wait_for(lock, std::chrono::nanoseconds(wait), [this] { return stopping_.load(); });
      }
    }
  }
  camera_.close();
  state_ = camera_.state();
}

}  // namespace geoposed::drivers
