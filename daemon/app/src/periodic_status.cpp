#include "geoposed/app/periodic_status.hpp"

namespace geoposed::app {

PeriodicStatus::PeriodicStatus(service::Publisher& publisher, const pipeline::StatusBoard& board,
                               StatusReporter reporter, double period_s,
                               std::function<void(const std::string&)> on_line)
    : publisher_(publisher),
      board_(board),
      reporter_(std::move(reporter)),
      on_line_(std::move(on_line)) {
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(period_s > 0 ? period_s : 1.0));
  publish_now();  // a client asking at once gets a state, not an empty one
  thread_ = std::thread([this, period] {
    std::unique_lock lock(mutex_);
    while (!cv_.wait_for(lock, period, [this] { return stopping_; })) {
      lock.unlock();
      publish_now();
      lock.lock();
    }
  });
}

PeriodicStatus::~PeriodicStatus() { stop(); }

void PeriodicStatus::publish_now() {
  // Only this object's thread, or stop() after joining it, get here: one at a time.
  const service::StatusReport st =
      reporter_.report(board_.snapshot(), StatusReporter::Clock::now());
  publisher_.publish(st);
  if (on_line_) on_line_(StatusReporter::summary(st));
}

void PeriodicStatus::stop() {
  {
    std::lock_guard lock(mutex_);
    if (stopped_) return;
    stopped_ = stopping_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  publish_now();
}

}  // namespace geoposed::app
