#pragma once
// ServiceRecorder: `geoposed run`'s recordings, started and stopped while the service
// publishes (`geoposectl record start|stop`, the configuration's `record:` section;
// docs/recording.md, "While the service runs").
//
//   driver threads --offer()--> [tap: the current Recording, if any] --> Recording:
//                     bounded queue (record.queue) --> writer thread: SessionRecorder
//   control thread:   start/stop requests (from the publisher's loop, replied to from
//                     here), record.max_duration_s, a recording's write error
//
// The tap sits where `run` hands its drivers' samples to the pipeline, so a recording
// holds the samples the filter is given. offer() never waits on the disk: without a
// recording it is one atomic load; with one, a try_push that drops and counts when the
// queue is full (Recording). Starting (directories, session.yaml) and stopping (the
// queue drained, the files flushed and synced) happen on the control thread only, so
// neither the drivers, the fusion thread nor the publisher's loop ever waits for them.
// A write error ends the recording (logged, kept in report() with its error); the
// service goes on. At most one recording runs at a time.
//
// Invariants: every request gets exactly one reply; report() is the current
// recording's counters (refreshed every `refresh`), or the last one's as it ended.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "geoposed/core/samples.hpp"
#include "geoposed/core/session.hpp"
#include "geoposed/recorder/record_config.hpp"
#include "geoposed/service/publisher.hpp"

namespace cv {
class Mat;
}

namespace geoposed::recorder {
class Recording;
}

namespace geoposed::app {

struct ServiceRecorderOptions {
  recorder::RecordConfig config;      ///< the `record:` section
  std::filesystem::path config_file;  ///< named in errors ("set record.directory in FILE")
  /// session.yaml's contents for a new recording (recording_metadata); may throw
  /// InputError (cam0 without calibration), which refuses the start.
  std::function<SessionMetadata()> metadata;
  std::string devices;                     ///< "gnss0 imu0 mag0", for the log
  bool sync = true;                        ///< syncfs at each flush (SessionRecorderConfig::sync)
  std::chrono::milliseconds refresh{100};  ///< the control thread's period
};

class ServiceRecorder {
 public:
  explicit ServiceRecorder(ServiceRecorderOptions options);
  ~ServiceRecorder();  ///< stop()
  ServiceRecorder(const ServiceRecorder&) = delete;
  ServiceRecorder& operator=(const ServiceRecorder&) = delete;

  /// Starts the control thread, and a recording when record.start is set (a failure to
  /// start it is logged and kept in report(); the service runs on).
  void start();
  /// Ends the recording ("service stopped"), answers what is still queued, joins.
  /// Idempotent.
  void stop();

  // ---- any thread, never waits on the disk ----
  /// A sample to record (camera frames are recorded only with their image, below).
  void offer(const Sample& sample);
  void offer(const CameraFrame& frame, const cv::Mat& image);
  bool recording() const { return active_.load(std::memory_order_acquire); }

  /// A client's request (called on the publisher's loop): queued for the control thread,
  /// which calls `reply` once.
  void request(service::RecordCommand command, std::function<void(service::RecordOutcome)> reply);
  /// The current recording, or the last one; active = false and no directory when none
  /// ran yet.
  service::RecordingReport report() const;

 private:
  struct Request {
    service::RecordCommand command;
    std::function<void(service::RecordOutcome)> reply;
  };
  void run();
  service::RecordOutcome begin(const std::string& directory);
  service::RecordOutcome end(const std::string& why);
  void refresh_report();

  ServiceRecorderOptions options_;
  std::atomic<bool> active_{false};
  mutable std::mutex tap_mutex_;  // guards tap_ (held for an offer, never across I/O)
  std::shared_ptr<recorder::Recording> tap_;
  // The control thread's:
  std::shared_ptr<recorder::Recording> current_;
  std::filesystem::path current_dir_;
  std::chrono::steady_clock::time_point started_at_;
  mutable std::mutex mutex_;  // guards requests_, stopping_, report_
  std::condition_variable wake_;
  std::deque<Request> requests_;
  bool stopping_ = false;
  service::RecordingReport report_;
  std::thread thread_;
};

/// "20261224T001502Z": a recording's directory name for the UTC time `unix_ns`.
std::string recording_name(std::int64_t unix_ns);

}  // namespace geoposed::app
