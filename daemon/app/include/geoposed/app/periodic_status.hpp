#pragma once
// PeriodicStatus: publishes the pipeline's status while a replay runs, as `run`'s main
// loop does between signals: every period, StatusReporter::report of the StatusBoard's
// snapshot goes to the publisher (and to `on_line`, e.g. sd_notify STATUS=). stop()
// publishes a last one (the final counters), so clients that stay after the replay
// (--linger) see where it ended.
//
// Owns one thread; stop() (or the destructor) ends and joins it without waiting out a
// period.

#include <condition_variable>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

#include "geoposed/app/status_reporter.hpp"
#include "geoposed/pipeline/status.hpp"
#include "geoposed/service/publisher.hpp"

namespace geoposed::app {

class PeriodicStatus {
 public:
  PeriodicStatus(service::Publisher& publisher, const pipeline::StatusBoard& board,
                 StatusReporter reporter, double period_s,
                 std::function<void(const std::string&)> on_line = {});
  ~PeriodicStatus();  ///< stop()
  PeriodicStatus(const PeriodicStatus&) = delete;
  PeriodicStatus& operator=(const PeriodicStatus&) = delete;

  /// Publishes the final status and joins the thread. Idempotent.
  void stop();

 private:
  void publish_now();

  service::Publisher& publisher_;
  const pipeline::StatusBoard& board_;
  StatusReporter reporter_;
  std::function<void(const std::string&)> on_line_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool stopping_ = false, stopped_ = false;
  std::thread thread_;
};

}  // namespace geoposed::app
