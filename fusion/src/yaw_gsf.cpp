#include "geoposed/fusion/yaw_gsf.hpp"

#include <cmath>
#include <numbers>

#include "geoposed/fusion/so3.hpp"

namespace geoposed::fusion {

void YawGsf::set_tilt(const Eigen::Vector3d& f_B) {
  if (!(f_B.norm() > 1e-6)) return;
  // The rotation taking the measured "up" in B to W's up; its yaw is arbitrary.
  q_t_ = Eigen::Quaterniond::FromTwoVectors(f_B.normalized(), Eigen::Vector3d::UnitZ());
  tilt_set_ = true;
}

void YawGsf::set_bias(const Eigen::Vector3d& b_g, const Eigen::Vector3d& b_a) {
  if (b_g.allFinite()) b_g_ = b_g;
  if (b_a.allFinite()) b_a_ = b_a;
}

ImuSample YawGsf::corrected(const ImuSample& s) const {
  ImuSample c = s;
  c.w_B -= b_g_;
  c.a_B -= b_a_;
  return c;
}

void YawGsf::add_imu(const ImuSample& s) {
  pending_.push_back(s);
  const TimestampNs horizon = s.t_ns - from_seconds(config_.max_delay_s);
  while (!pending_.empty() && pending_.front().t_ns <= horizon) {
    propagate(pending_.front());
    pending_.pop_front();
  }
}

// Rotates the gyro rate so that the predicted "up" of q_WB moves towards the measured
// specific force, whose expected value in W is gravity plus the centripetal acceleration
// w_z x v of a turn (without that term a steady turn tilts the estimate until it hides
// the very acceleration that makes yaw observable). Only near 1 g in magnitude. The gain
// falls with the longitudinal acceleration GNSS shows (it has no yaw-free model here:
// gyro only while it lasts). (PX4's smooth de-weighting by |f| against g per sample,
// ahrsCalcAccelGain, was tried: on the 1 Hz GSF test circle the per-sample noise of |f|
// took the estimator's yaw from 4.9 to 9-12 deg off.)
YawGsf::TiltCorrection YawGsf::tilt_correction(const Eigen::Quaterniond& q_WB,
                                               const Eigen::Vector2d* v_EN,
                                               const ImuSample& s) const {
  const double f = s.a_B.norm();
  const double g = config_.gravity_mps2;
  if (!(f > 0.5 * g && f < 1.5 * g)) return {};
  // The GNSS acceleration less the centripetal part the correction models (|w_z| |v|,
  // perpendicular to the velocity): the longitudinal acceleration it cannot model.
  const double w_z = (q_WB * s.w_B).z();
  const double a_c = v_EN ? std::fabs(w_z) * speed_ : 0.0;
  const double a_long = std::sqrt(std::max(accel_h_ * accel_h_ - a_c * a_c, 0.0));
  const double k_a = config_.tilt_accel_limit_mps2 > 0.0
                         ? 1.0 - std::min(a_long / config_.tilt_accel_limit_mps2, 1.0)
                         : 1.0;
  // Only a bias-corrected gyro (set_bias) may run alone: an uncorrected one drifts the
  // tilt by its bias (measured: a walker without a rest period, its bank de-weighted by
  // the gait's GNSS accelerations, reset a right magnetometer yaw).
  const double gain = config_.tilt_gain_per_s * (b_g_.isZero() ? 1.0 : k_a * k_a);
  if (!(gain > 0.0)) return {};
  Eigen::Vector3d f_W = config_.gravity_mps2 * Eigen::Vector3d::UnitZ();
  if (v_EN) {
    f_W.x() -= w_z * v_EN->y();
    f_W.y() += w_z * v_EN->x();
  }
  const Eigen::Vector3d up_B = q_WB.conjugate() * f_W.normalized();
  return {(s.a_B / f).cross(up_B), gain, k_a};
}

double YawGsf::turn_gate() const {
  if (!(config_.tilt_bias_turn_limit_rad_s > 0.0)) return 1.0;
  const double a =
      1.0 - std::min(std::fabs(turn_rate_lp_) / config_.tilt_bias_turn_limit_rad_s, 1.0);
  return a * a;
}

Eigen::Vector3d YawGsf::tilt_corrected_rate(const Eigen::Quaterniond& q_WB,
                                            const Eigen::Vector2d* v_EN, const ImuSample& s,
                                            double dt, double gate,
                                            Eigen::Vector3d& b_tilt) const {
  const TiltCorrection c = tilt_correction(q_WB, v_EN, s);
  const Eigen::Vector3d w = s.w_B - b_tilt + c.gain * c.e;
  if (config_.tilt_gain_per_s > 0.0 && config_.tilt_bias_gain_per_s2 > 0.0 && c.gain > 0.0)
    b_tilt -= config_.tilt_bias_gain_per_s2 * c.k_a * c.k_a * gate * dt * c.e;
  return w;
}

void YawGsf::propagate_tilt(const ImuSample& s, double dt) {
  const double alpha = std::min(dt / std::max(config_.tilt_bias_turn_tau_s, 1e-3), 1.0);
  turn_rate_lp_ += alpha * ((q_t_ * (s.w_B - b_tilt_)).z() - turn_rate_lp_);
  q_t_ = (q_t_ * quat_exp(tilt_corrected_rate(q_t_, nullptr, s, dt, turn_gate(), b_tilt_) * dt))
             .normalized();
}

void YawGsf::propagate(const ImuSample& raw) {
  const ImuSample s = corrected(raw);
  if (!tilt_set_) {
    last_t_ = s.t_ns;
    return;
  }
  const double dt = last_t_ ? to_seconds(s.t_ns - *last_t_) : 0.0;
  last_t_ = s.t_ns;
  if (!(dt > 0.0) || dt > 0.5) return;
  propagate_tilt(s, dt);
  if (!started_) return;  // tilt only, yaw arbitrary
  // Each model carries its own attitude (PX4 does the same): the centripetal term of the
  // tilt correction depends on the model's yaw, and a shared tilt would couple a wrong
  // yaw back into every model.
  const double qa = config_.accel_noise_mps2 * config_.accel_noise_mps2 * dt;
  const double qy = config_.yaw_noise_rad_s * config_.yaw_noise_rad_s * dt;
  const bool with_bias = config_.yaw_rate_bias_sigma_rad_s > 0.0;
  const double qb = with_bias ? config_.yaw_rate_bias_walk * config_.yaw_rate_bias_walk * dt : 0.0;
  const double gate = turn_gate();  // (one turn rate for every model)
  for (Model& m : models_) {
    m.q_WB = (m.q_WB * quat_exp(tilt_corrected_rate(m.q_WB, &m.v, s, dt, gate, m.b_tilt) * dt))
                 .normalized();
    if (m.b_up != 0.0)
      m.q_WB = (Eigen::AngleAxisd(-m.b_up * dt, Eigen::Vector3d::UnitZ()) * m.q_WB).normalized();
    const Eigen::Vector3d u = m.q_WB * s.a_B;  // specific force in W
    m.v += dt * u.head<2>();
    // d(Rz(dpsi) u)/d dpsi at 0 = (-u_y, u_x); dpsi' = -db_up.
    Eigen::Matrix4d F = Eigen::Matrix4d::Identity();
    F(0, 2) = -dt * u.y();
    F(1, 2) = dt * u.x();
    F(2, 3) = -dt;
    m.P = F * m.P * F.transpose();
    m.P(0, 0) += qa;
    m.P(1, 1) += qa;
    m.P(2, 2) += qy;
    m.P(3, 3) += qb;
  }
}

void YawGsf::add_velocity(TimestampNs t_ns, const Eigen::Vector2d& z, const Eigen::Matrix2d& cov) {
  if (!z.allFinite() || !cov.allFinite()) return;
  // Bring the bank to the measurement's time (a measurement older than the bank's time
  // is applied where the bank is).
  while (!pending_.empty() && pending_.front().t_ns <= t_ns) {
    propagate(pending_.front());
    pending_.pop_front();
  }
  // The horizontal acceleration over the newest accel_window_s (or more) of velocities.
  if (!recent_v_.empty() && t_ns <= recent_v_.back().first) recent_v_.clear();  // time went back
  recent_v_.emplace_back(t_ns, z);
  const TimestampNs window = from_seconds(config_.accel_window_s);
  while (recent_v_.size() > 2 && t_ns - recent_v_[1].first >= window) recent_v_.pop_front();
  const double span = to_seconds(t_ns - recent_v_.front().first);
  if (span > 5.0 * config_.accel_window_s + 1.0) {
    accel_h_ = 0.0;  // a gap: no acceleration known
  } else if (span >= 0.5 * config_.accel_window_s) {
    accel_h_ = (z - recent_v_.front().second).norm() / span;
  }
  speed_ = z.norm();
  if (!tilt_set_) return;
  const double floor2 = config_.velocity_sigma_floor_mps * config_.velocity_sigma_floor_mps;
  const Eigen::Matrix2d R = cov + floor2 * Eigen::Matrix2d::Identity();
  if (!started_) {
    const double spacing = 2.0 * std::numbers::pi / kModels;
    for (int k = 0; k < kModels; ++k) {
      Model& m = models_[k];
      m.v = z;
      m.q_WB =
          (Eigen::AngleAxisd(-std::numbers::pi + spacing * (k + 0.5), Eigen::Vector3d::UnitZ()) *
           q_t_)
              .normalized();
      m.b_up = 0.0;
      m.b_tilt = b_tilt_;
      m.P.setZero();
      m.P.topLeftCorner<2, 2>() = R;
      m.P(2, 2) = 0.25 * spacing * spacing;
      m.P(3, 3) = config_.yaw_rate_bias_sigma_rad_s * config_.yaw_rate_bias_sigma_rad_s;
      weights_[k] = 1.0 / kModels;
    }
    started_ = true;
    last_velocity_t_ = t_ns;
    return;
  }
  const bool after_gap = config_.max_velocity_gap_s > 0.0 && last_velocity_t_ &&
                         to_seconds(t_ns - *last_velocity_t_) > config_.max_velocity_gap_s;
  last_velocity_t_ = t_ns;
  if (after_gap) {
    for (Model& m : models_) {
      m.v = z;
      m.P.topRows<2>().setZero();
      m.P.leftCols<2>().setZero();
      m.P.topLeftCorner<2, 2>() = R;
    }
    ++restarts_;
    return;
  }
  std::array<double, kModels> likelihood{};
  double total = 0.0;
  for (int k = 0; k < kModels; ++k) {
    Model& m = models_[k];
    const Eigen::Vector2d y = z - m.v;
    const Eigen::Matrix2d S = m.P.topLeftCorner<2, 2>() + R;
    const Eigen::Matrix2d S_inv = S.inverse();
    const Eigen::Matrix<double, 4, 2> K = m.P.leftCols<2>() * S_inv;
    const Eigen::Vector4d dx = K * y;
    m.v += dx.head<2>();
    m.q_WB = (Eigen::AngleAxisd(dx(2), Eigen::Vector3d::UnitZ()) * m.q_WB).normalized();
    m.b_up += dx(3);
    Eigen::Matrix4d I_KH = Eigen::Matrix4d::Identity();
    I_KH.leftCols<2>() -= K;
    m.P = I_KH * m.P * I_KH.transpose() + K * R * K.transpose();
    m.P = 0.5 * (m.P + m.P.transpose());
    const double d2 = y.dot(S_inv * y);
    likelihood[k] = std::exp(-0.5 * std::min(d2, 200.0)) /
                    (2.0 * std::numbers::pi * std::sqrt(std::max(S.determinant(), 1e-12)));
    total += weights_[k] * likelihood[k];
  }
  if (!(total > 1e-300)) {
    weights_.fill(1.0 / kModels);  // every model failed: start the weighting afresh
  } else {
    for (int k = 0; k < kModels; ++k) weights_[k] = weights_[k] * likelihood[k] / total;
  }
  ++updates_;
}

int YawGsf::best_model() const {
  int best = 0;
  for (int k = 1; k < kModels; ++k)
    if (weights_[k] > weights_[best]) best = k;
  return best;
}

double YawGsf::yaw_offset(int k, int ref) const {
  // The yaw of q_k relative to q_ref about W up (exact when their tilts agree).
  const Eigen::Matrix3d E = (models_[k].q_WB * models_[ref].q_WB.conjugate()).toRotationMatrix();
  return std::atan2(E(1, 0), E(0, 0));
}

double YawGsf::mean_offset(int ref) const {
  double s = 0.0, c = 0.0;
  for (int k = 0; k < kModels; ++k) {
    const double d = yaw_offset(k, ref);
    s += weights_[k] * std::sin(d);
    c += weights_[k] * std::cos(d);
  }
  return std::atan2(s, c);
}

double YawGsf::yaw() const {
  const Eigen::Matrix3d R = q_WB().toRotationMatrix();
  return std::atan2(R(1, 0), R(0, 0));
}

double YawGsf::yaw_sigma() const {
  if (!started_) return std::numbers::pi;
  const int ref = best_model();
  const double mean = mean_offset(ref);
  double var = 0.0;
  for (int k = 0; k < kModels; ++k) {
    const double d = wrap_angle(yaw_offset(k, ref) - mean);
    var += weights_[k] * (models_[k].P(2, 2) + d * d);
  }
  return std::sqrt(var);
}

double YawGsf::yaw_rate_bias() const {
  if (!started_) return 0.0;
  double b = 0.0;
  for (int k = 0; k < kModels; ++k) b += weights_[k] * models_[k].b_up;
  return b;
}

Eigen::Quaterniond YawGsf::q_WB() const {
  Eigen::Quaterniond q = q_t_;
  double b_up = 0.0;
  Eigen::Vector3d b_tilt = b_tilt_;
  if (started_) {
    const int ref = best_model();
    q = Eigen::AngleAxisd(mean_offset(ref), Eigen::Vector3d::UnitZ()) * models_[ref].q_WB;
    b_up = models_[ref].b_up;
    b_tilt = models_[ref].b_tilt;
  }
  // On to the newest IMU sample with the gyro alone.
  std::optional<TimestampNs> t = last_t_;
  double ahead_s = 0.0;
  for (const ImuSample& s : pending_) {
    if (t && s.t_ns > *t) {
      q = q * quat_exp((s.w_B - b_g_ - b_tilt) * to_seconds(s.t_ns - *t));
      ahead_s += to_seconds(s.t_ns - *t);
    }
    t = s.t_ns;
  }
  if (b_up != 0.0) q = Eigen::AngleAxisd(-b_up * ahead_s, Eigen::Vector3d::UnitZ()) * q;
  return q.normalized();
}

}  // namespace geoposed::fusion
