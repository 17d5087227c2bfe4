#include "geoposed/recorder/recording.hpp"

#include <spdlog/spdlog.h>

#include "geoposed/core/error.hpp"

namespace geoposed::recorder {

Recording::Recording(std::unique_ptr<SessionRecorder> recorder, RecordingOptions options)
    : recorder_(std::move(recorder)),
      options_(std::move(options)),
      queue_(options_.queue_capacity) {
  if (!options_.clock) options_.clock = [] { return monotonic_now(); };
}

Recording::~Recording() { stop(); }

void Recording::start() {
  started_ = true;
  thread_ = std::thread([this] { run(); });
}

bool Recording::push(Item item) {
  if (failed_) return false;
  const int id = static_cast<int>(stream_of(item.sample));
  const bool queued = queue_.try_push(std::move(item));
  std::lock_guard lock(counters_mutex_);
  ++offered_[id];
  if (!queued && !failed_) ++dropped_[id];
  return queued;
}

bool Recording::offer(Sample sample) { return push(Item{std::move(sample), {}}); }

bool Recording::offer(const CameraFrame& frame, const cv::Mat& image) {
  return push(Item{frame, image});
}

void Recording::write(const Item& item, TimestampNs now) {
  std::lock_guard lock(mutex_);
  if (std::holds_alternative<CameraFrame>(item.sample) && !item.image.empty())
    recorder_->record(std::get<CameraFrame>(item.sample), item.image, now);
  else
    recorder_->record(item.sample, now);
}

void Recording::run() {
  try {
    for (;;) {
      bool timed_out = false;
      std::optional<Item> item = queue_.pop_for(options_.wake_period, timed_out);
      const TimestampNs now = options_.clock();
      if (item) {
        write(*item, now);
      } else if (timed_out) {
        std::lock_guard lock(mutex_);
        recorder_->tick(now);
      } else {
        break;  // closed and drained
      }
    }
    std::lock_guard lock(mutex_);
    recorder_->close();
  } catch (const std::exception& e) {
    failed_ = true;
    queue_.close();
    spdlog::error("recording stopped: {}", e.what());
  }
}

bool Recording::stop() {
  if (stopped_) return !failed_;
  stopped_ = true;
  queue_.close();
  if (thread_.joinable()) thread_.join();
  if (!started_) {  // never started: close what the constructor wrote
    try {
      std::lock_guard lock(mutex_);
      recorder_->close();
    } catch (const std::exception& e) {
      failed_ = true;
      spdlog::error("recording stopped: {}", e.what());
    }
  }
  return !failed_;
}

RecordingStats Recording::stats() const {
  RecordingStats s;
  {
    std::lock_guard lock(mutex_);
    s.counts = recorder_->counts();
    s.origin_source = recorder_->origin_source();
    s.origin = recorder_->origin();
    s.error = recorder_->error();
  }
  std::lock_guard lock(counters_mutex_);
  s.offered = offered_;
  s.dropped = dropped_;
  return s;
}

}  // namespace geoposed::recorder
