#pragma once
// V4l2CameraDriver: a V4l2Camera on its own thread (the thread the daemon owns for cam0),
// on CLOCK_MONOTONIC. The thread steps the camera (poll timeouts of poll_timeout_ms, so a
// stop is seen within that) and sleeps out reconnection backoffs on a condition variable
// that stop() ends. Frames go to the callback on the driver's thread: keep it short
// (push into a queue).

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "geoposed/drivers/v4l2/camera.hpp"

namespace geoposed::drivers {

class V4l2CameraDriver {
 public:
  /// `sys`: the system-call layer (system_v4l2_syscalls() live); it must outlive the driver.
  V4l2CameraDriver(V4l2CameraConfig config, V4l2Camera::FrameCallback on_frame,
                   V4l2Syscalls& sys = system_v4l2_syscalls());
  ~V4l2CameraDriver();  ///< stop()
  V4l2CameraDriver(const V4l2CameraDriver&) = delete;
  V4l2CameraDriver& operator=(const V4l2CameraDriver&) = delete;

  void start();
  void stop();  ///< joins the thread; the device is closed

  V4l2Camera::State state() const { return state_.load(); }
  V4l2CameraStats stats() const;

 private:
  void loop();

  V4l2Camera camera_;
  mutable std::mutex mutex_;  // guards stats_
  V4l2CameraStats stats_;
  std::mutex stop_mutex_;
  std::condition_variable stop_cv_;
  std::atomic<bool> stopping_{false};
  std::atomic<V4l2Camera::State> state_{V4l2Camera::State::kClosed};
  std::thread thread_;
};

}  // namespace geoposed::drivers
