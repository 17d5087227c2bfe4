#include "geoposed/pipeline/pacer.hpp"

#include <algorithm>
#include <ctime>
#include <limits>
#include <string>

namespace geoposed::pipeline {

namespace {
void sleep_until_monotonic(TimestampNs t) {
  timespec ts{static_cast<time_t>(t / kNanosecondsPerSecond),
              static_cast<long>(t % kNanosecondsPerSecond)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) != 0) {
  }
}
}  // namespace

Pacer::Pacer(double speed, StopFn stop)
    : Pacer(speed, monotonic_now, sleep_until_monotonic, std::move(stop)) {}

Pacer::Pacer(double speed, NowFn now, SleepUntilFn sleep_until, StopFn stop, DurationNs max_gap)
    : speed_(speed),
      now_(std::move(now)),
      sleep_until_(std::move(sleep_until)),
      stop_(std::move(stop)),
      max_gap_(max_gap) {}

bool Pacer::wait_for(TimestampNs t_ns) {
  const bool first = !started_;
  const bool gap = started_ && t_ns - last_t_ > max_gap_;
  if (gap) {
    ++gaps_skipped_;
    gap_from_ = last_t_;
    gap_to_ = t_ns;
  }
  started_ = true;
  last_t_ = t_ns;
  if (unpaced()) return true;
  if (first || gap) {  // (re-)anchor: this sample is released now
    session_anchor_ = t_ns;
    wall_anchor_ = now_();
    return true;
  }
  const double offset = static_cast<double>(t_ns - session_anchor_) / speed_;
  const TimestampNs due = wall_anchor_ + static_cast<TimestampNs>(offset);
  for (TimestampNs now = now_(); now < due; now = now_()) {
    if (stop_ && stop_()) return false;
    sleep_until_(std::min(due, now + kSleepSlice));
  }
  return true;
}

bool parse_speed(const std::string& text, double& speed) {
  if (text == "max") {
    speed = std::numeric_limits<double>::infinity();
    return true;
  }
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used != text.size() || !(v > 0) || !std::isfinite(v)) return false;
    speed = v;
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace geoposed::pipeline
