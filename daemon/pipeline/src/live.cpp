#include "geoposed/pipeline/live.hpp"

namespace geoposed::pipeline {
namespace {

LivePipeline::Kind kind_of(const Sample& s) {
  if (std::holds_alternative<MagSample>(s)) return LivePipeline::kMag;
  if (std::holds_alternative<NmeaSentence>(s)) return LivePipeline::kNmea;
  if (std::holds_alternative<PpsEdge>(s)) return LivePipeline::kPps;
  if (std::holds_alternative<CameraFrame>(s)) return LivePipeline::kCamera;
  return LivePipeline::kImu;
}

}  // namespace

LivePipeline::LivePipeline(LiveOptions options)
    : options_(std::move(options)),
      fanout_(options_.sinks),
      queue_(options_.queue_capacity),
      stage_(options_.stage, fanout_) {}

LivePipeline::~LivePipeline() { stop(); }

void LivePipeline::start() {
  thread_ = std::thread([this] { run(); });
}

bool LivePipeline::offer(Sample sample) {
  const Kind k = kind_of(sample);
  const bool queued = queue_.try_push(std::move(sample));
  std::lock_guard lock(counters_mutex_);
  ++offered_[k];
  if (!queued) ++dropped_[k];
  return queued;
}

void LivePipeline::run() {
  for (;;) {
    bool timed_out = false;
    std::optional<Sample> s = queue_.pop_for(options_.idle_progress, timed_out);
    if (s) {
      std::lock_guard lock(mutex_);
      stage_.process(*s);
    } else if (!timed_out) {
      break;  // closed and drained
    }
    if (options_.on_progress) options_.on_progress();
  }
  std::lock_guard lock(mutex_);
  stage_.finish();
}

void LivePipeline::stop() {
  if (stopped_) return;
  stopped_ = true;
  queue_.close();
  if (thread_.joinable()) thread_.join();
}

LiveStats LivePipeline::stats() const {
  LiveStats s;
  {
    std::lock_guard lock(mutex_);
    s = status_of(stage_);
  }
  {
    std::lock_guard lock(counters_mutex_);
    s.offered = offered_;
    s.dropped = dropped_;
  }
  s.queued = queue_.size();
  return s;
}

}  // namespace geoposed::pipeline
