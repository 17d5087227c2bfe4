#include "geoposed/pipeline/slam_feedback.hpp"

#include <fmt/format.h>

#include <stdexcept>

namespace geoposed::pipeline {

const char* to_string(SlamFeedbackMode mode) {
  switch (mode) {
    case SlamFeedbackMode::kOrientation:
      return "orientation";
    case SlamFeedbackMode::kPose:
      return "pose";
  }
  return "";
}

std::optional<SlamFeedbackMode> slam_feedback_mode_from_string(const std::string& name) {
  if (name == "orientation") return SlamFeedbackMode::kOrientation;
  if (name == "pose") return SlamFeedbackMode::kPose;
  return std::nullopt;
}

fusion::PoseMeasurement feedback_measurement(const SlamFeedbackConfig& config, const Pose& T_B_C,
                                             const PoseEstimate& filter_camera,
                                             const PoseEstimate& slam_camera) {
  fusion::PoseMeasurement m;
  m.t_ns = slam_camera.t_ns;
  m.T_W_S = Pose{slam_camera.q_WX.normalized(), slam_camera.p_WX};
  m.T_B_S = T_B_C;
  m.cov.setZero();
  const double s_p = config.position_sigma_m, s_q = config.orientation_sigma_rad;
  m.cov.diagonal() << s_p * s_p, s_p * s_p, s_p * s_p, s_q * s_q, s_q * s_q, s_q * s_q;
  m.has_position = config.mode == SlamFeedbackMode::kPose;
  if (filter_camera.covariance && filter_camera.covariance->allFinite())
    m.cov += config.prior_share * *filter_camera.covariance;
  return m;
}

FeedbackSchedule::FeedbackSchedule(DurationNs delay_ns, Policy policy)
    : delay_ns_(delay_ns), policy_(policy) {}

void FeedbackSchedule::expect(TimestampNs t_k) {
  std::lock_guard lock(mutex_);
  entries_.push_back(Entry{t_k, false, false, std::nullopt});
  ++counters_.frames;
}

bool FeedbackSchedule::withdraw(TimestampNs t_k) {
  std::lock_guard lock(mutex_);
  if (entries_.size() <= posted_ || entries_.back().t_k != t_k) return false;
  entries_.pop_back();
  --counters_.frames;
  return true;
}

void FeedbackSchedule::post(TimestampNs t_k, std::optional<fusion::PoseMeasurement> m,
                            bool skipped) {
  {
    std::lock_guard lock(mutex_);
    if (closed_) return;  // after finish() (the end of input) or a failure
    if (dropped_unposted_ > 0) {  // kDropLate: this one was dropped as late already
      --dropped_unposted_;
      return;
    }
    if (posted_ >= entries_.size() || entries_[posted_].t_k != t_k)
      throw std::logic_error(fmt::format(
          "SLAM feedback: result for frame {} ns, but the next frame expected is {}", t_k,
          posted_ < entries_.size() ? fmt::format("{} ns", entries_[posted_].t_k) : "none"));
    Entry& e = entries_[posted_++];
    e.posted = true;
    e.skipped = skipped;
    e.m = std::move(m);
  }
  posted_cv_.notify_all();
}

void FeedbackSchedule::take_front(std::vector<fusion::PoseMeasurement>& out) {
  Entry& e = entries_.front();
  if (e.m) {
    out.push_back(std::move(*e.m));
    ++counters_.measurements;
  } else if (e.skipped) {
    ++counters_.skipped_period;
  } else {
    ++counters_.no_slam_pose;
  }
  entries_.pop_front();
  --posted_;
}

void FeedbackSchedule::take_due(TimestampNs t, std::vector<fusion::PoseMeasurement>& out) {
  std::unique_lock lock(mutex_);
  while (!entries_.empty()) {
    const bool due = entries_.front().t_k + delay_ns_ < t;
    if (posted_ > 0 && (due || policy_ == Policy::kDropLate)) {
      take_front(out);
      continue;
    }
    if (!due) return;
    if (policy_ == Policy::kDropLate || closed_) {
      entries_.pop_front();  // not posted (posted_ == 0)
      if (!closed_) {
        ++counters_.late;
        ++dropped_unposted_;
      }
      continue;
    }
    posted_cv_.wait(lock, [&] { return posted_ > 0 || closed_; });
  }
}

void FeedbackSchedule::close() {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  posted_cv_.notify_all();
}

void FeedbackSchedule::finish() {
  {
    std::lock_guard lock(mutex_);
    counters_.pending_at_end += entries_.size();
    entries_.clear();
    posted_ = 0;
    closed_ = true;
  }
  posted_cv_.notify_all();
}

FeedbackCounters FeedbackSchedule::counters() const {
  std::lock_guard lock(mutex_);
  return counters_;
}

}  // namespace geoposed::pipeline
