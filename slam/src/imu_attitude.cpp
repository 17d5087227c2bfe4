#include "geoposed/slam/imu_attitude.hpp"

#include <cmath>

namespace geoposed::slam {

void ImuAttitude::add(const ImuSample& s) {
  if (!s.w_B.allFinite() || !s.a_B.allFinite()) return;
  if (last_ && s.t_ns <= last_->t_ns) return;
  if (last_) {
    // Midpoint rule on the rate; dt from integer ns.
    const double dt = to_seconds(s.t_ns - last_->t_ns);
    const Eigen::Vector3d w = 0.5 * (s.w_B + last_->w_B);
    const double angle = w.norm() * dt;
    if (angle > 0)
      q_B0_B_ = (q_B0_B_ * Eigen::Quaterniond(Eigen::AngleAxisd(angle, w.normalized()))).normalized();
  }
  last_ = s;
  ++samples_;
  if (!f_B0_ && f_count_ < config_.gravity_samples) {
    f_sum_B0_ += q_B0_B_ * s.a_B;
    ++f_count_;
  }
  history_.push_back(Stamped{s.t_ns, q_B0_B_});
  while (history_.size() > 2 && history_.front().t_ns < s.t_ns - config_.history_ns)
    history_.pop_front();
}

std::optional<Eigen::Quaterniond> ImuAttitude::attitude_at(TimestampNs t) {
  if (static_cast<int>(samples_) < config_.min_samples || history_.empty()) return std::nullopt;
  if (!q_G_B0_) {
    const Eigen::Vector3d f = f_sum_B0_ / std::max(f_count_, 1);
    if (!f.allFinite() || !(f.norm() > 1e-6)) return std::nullopt;
    // At rest the specific force points up: G's z is its direction (the smallest
    // rotation taking it there; yaw arbitrary).
    f_B0_ = f;
    q_G_B0_ = Eigen::Quaterniond::FromTwoVectors(f, Eigen::Vector3d::UnitZ()).normalized();
  }
  Eigen::Quaterniond q_B0_B;
  if (t <= history_.front().t_ns) {
    q_B0_B = history_.front().q_B0_B;
  } else if (t >= history_.back().t_ns) {
    q_B0_B = history_.back().q_B0_B;
  } else {
    std::size_t i = 1;
    while (history_[i].t_ns < t) ++i;
    const Stamped& a = history_[i - 1];
    const Stamped& b = history_[i];
    const double u = static_cast<double>(t - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
    q_B0_B = a.q_B0_B.slerp(u, b.q_B0_B);
  }
  return (*q_G_B0_ * q_B0_B).normalized();
}

}  // namespace geoposed::slam
