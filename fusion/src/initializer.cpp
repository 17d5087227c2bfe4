#include "geoposed/fusion/initializer.hpp"

#include <algorithm>
#include <cmath>

namespace geoposed::fusion {

Eigen::Quaterniond attitude_from_gravity(const Eigen::Vector3d& f_B, double yaw_rad) {
  // f_B = g R^T e_z = g (-sin(pitch), sin(roll) cos(pitch), cos(roll) cos(pitch)) for
  // R = Rz(yaw) Ry(pitch) Rx(roll).
  const double roll = std::atan2(f_B.y(), f_B.z());
  const double pitch = std::atan2(-f_B.x(), std::hypot(f_B.y(), f_B.z()));
  return (Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .normalized();
}

// A rotation by psi about up turns azimuths clockwise-from-north by -psi.
double yaw_from_magnetometer(const Eigen::Quaterniond& q_rp, const Eigen::Vector3d& m_B,
                             double declination_rad) {
  return azimuth_of(q_rp * m_B) - declination_rad;
}

double yaw_from_course(const Eigen::Quaterniond& q_rp, const Eigen::Vector3d& forward_B,
                       double course_rad) {
  return azimuth_of(q_rp * forward_B) - course_rad;
}

void Initializer::add_mag(const MagSample& m, double declination_rad) {
  last_mag_ = m;
  last_declination_ = declination_rad;
}

void Initializer::add_gnss(const GnssMeasurement& m) {
  last_fix_ = m;
  if (m.velocity)
    gsf_.add_velocity(m.t_ns, m.velocity->v_WA.head<2>(), m.velocity->cov_W.topLeftCorner<2, 2>());
}

std::optional<FilterState> Initializer::try_initialise(const ImuSample& s,
                                                       const StationaryDetector& det) {
  if (!gsf_.tilt_set() && det.mean_accel().norm() > 1.0) gsf_.set_tilt(det.mean_accel());
  gsf_.add_imu(s);
  still_.add(s);
  if (!last_fix_) return std::nullopt;
  const GnssMeasurement& fix = *last_fix_;
  const double fix_age = to_seconds(s.t_ns - fix.t_ns);
  if (fix_age > config_.max_fix_age_s || fix_age < -config_.max_fix_age_s) return std::nullopt;
  const bool have_mag = config_.use_magnetometer && last_mag_ &&
                        std::fabs(to_seconds(s.t_ns - last_mag_->t_ns)) <= config_.max_mag_age_s;
  const bool det_rest =
      det.stationary() && to_seconds(det.stationary_for_ns()) >= config_.static_min_s;
  const bool held_still =
      still_.stationary() && to_seconds(still_.stationary_for_ns()) >= config_.static_min_s;
  const bool at_rest = det_rest || held_still;
  double speed = 0.0;
  if (fix.velocity) speed = fix.velocity->v_WA.head<2>().norm();
  const bool moving = fix.velocity && speed >= config_.moving_min_speed_mps;
  const bool gsf_ready = gsf_.started() && gsf_.yaw_sigma() < config_.gsf_max_sigma_rad;

  enum class YawSource { kMag, kGsf, kCourse, kUnaligned } source;
  if (have_mag && (at_rest || moving)) {
    source = YawSource::kMag;
  } else if (gsf_ready && (at_rest || fix.velocity)) {
    source = YawSource::kGsf;
  } else if (config_.assume_forward && moving) {
    source = YawSource::kCourse;
  } else if (config_.start_unaligned && (at_rest || moving)) {
    source = YawSource::kUnaligned;
  } else {
    return std::nullopt;
  }

  const Eigen::Vector3d f_B = det_rest || !held_still ? det.mean_accel() : still_.mean_accel();
  if (!(f_B.norm() > 1.0)) return std::nullopt;
  const Eigen::Quaterniond q_rp = attitude_from_gravity(f_B, 0.0);
  Eigen::Quaterniond q_WB;
  double sigma_yaw = 0.0;
  switch (source) {
    case YawSource::kMag: {
      const Eigen::Vector3d m_h = q_rp * last_mag_->m_B;
      if (m_h.head<2>().norm() < 2.0) return std::nullopt;
      const double yaw = yaw_from_magnetometer(q_rp, last_mag_->m_B, last_declination_);
      q_WB = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * q_rp;
      sigma_yaw = config_.sigmas.yaw_mag_rad;
      method_ = at_rest ? "static-mag" : "moving-mag";
      break;
    }
    case YawSource::kGsf:
      q_WB = gsf_.q_WB();
      sigma_yaw = std::max(gsf_.yaw_sigma(), config_.sigmas.yaw_gsf_min_rad);
      method_ = at_rest ? "static-gsf" : "moving-gsf";
      break;
    case YawSource::kCourse: {
      const Eigen::Vector3d fwd_W = q_rp * config_.forward_B;
      if (fwd_W.head<2>().norm() < 0.3) return std::nullopt;  // forward axis near vertical
      const double yaw = yaw_from_course(q_rp, config_.forward_B, azimuth_of(fix.velocity->v_WA));
      q_WB = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * q_rp;
      sigma_yaw = config_.sigmas.yaw_course_rad;
      method_ = "moving-course";
      break;
    }
    case YawSource::kUnaligned: {
      constexpr double kUniformSigma = 1.8137993642342178;  // pi / sqrt(3)
      if (gsf_.started()) {
        q_WB = Eigen::AngleAxisd(yaw_of(gsf_.q_WB()), Eigen::Vector3d::UnitZ()) * q_rp;
        sigma_yaw = std::clamp(gsf_.yaw_sigma(), config_.gsf_max_sigma_rad, kUniformSigma);
      } else {
        q_WB = q_rp;
        sigma_yaw = kUniformSigma;
      }
      method_ = at_rest ? "static-unaligned" : "moving-unaligned";
      aligned_ = false;
      break;
    }
  }
  if (source != YawSource::kUnaligned) aligned_ = true;
  FilterState st;
  st.x.t_ns = s.t_ns;
  st.x.q_WB = q_WB.normalized();
  const InitialSigmas& sg = config_.sigmas;
  st.P.setZero();
  Eigen::Matrix3d vel_cov;
  if (at_rest) {
    st.x.v_WB.setZero();
    vel_cov = Eigen::Matrix3d::Identity() * (sg.velocity_static_mps * sg.velocity_static_mps);
  } else {
    // Horizontal velocity from the fix; vertical assumed ~0 unless measured.
    st.x.v_WB = fix.velocity->v_WA;
    vel_cov = fix.velocity->cov_W;
    if (fix.velocity->horizontal_only) {
      st.x.v_WB.z() = 0.0;
      vel_cov.row(2).setZero();
      vel_cov.col(2).setZero();
      vel_cov(2, 2) = 0.5 * 0.5;
    }
    vel_cov += Eigen::Matrix3d::Identity() * 0.1 * 0.1;  // change since the fix time
  }
  // Position: antenna fix through the lever arm, moved to the IMU time.
  st.x.p_WB = fix.position.p_WA - st.x.q_WB * config_.p_BA + st.x.v_WB * fix_age;
  Eigen::Matrix3d pos_cov = fix.position.cov_W;
  if (fix.position.horizontal_only) pos_cov(2, 2) = std::max(pos_cov(2, 2), 100.0);
  pos_cov += vel_cov * fix_age * fix_age;
  constexpr int kP = ErrorIndex::kP, kT = ErrorIndex::kTheta, kV = ErrorIndex::kV,
                kG = ErrorIndex::kBg, kA = ErrorIndex::kBa;
  st.P.block<3, 3>(kP, kP) = pos_cov;
  st.P.block<3, 3>(kV, kV) = vel_cov;
  const double rp = at_rest && source != YawSource::kGsf && source != YawSource::kUnaligned
                        ? sg.roll_pitch_rad
                        : 3.0 * sg.roll_pitch_rad;
  st.P.block<3, 3>(kT, kT) = body_orientation_covariance(
      st.x.q_WB, Eigen::Vector3d(rp * rp, rp * rp, sigma_yaw * sigma_yaw).asDiagonal());
  st.P.block<3, 3>(kG, kG) = Eigen::Matrix3d::Identity() * (sg.gyro_bias * sg.gyro_bias);
  st.P.block<3, 3>(kA, kA) = Eigen::Matrix3d::Identity() * (sg.accel_bias * sg.accel_bias);

  if (have_mag) {  // the reference of the disturbance check, whatever gave the yaw
    const Eigen::Vector3d m_W = st.x.q_WB * last_mag_->m_B;
    field_norm_ = m_W.norm();
    field_incl_ = std::atan2(-m_W.z(), m_W.head<2>().norm());
  }
  return st;
}

}  // namespace geoposed::fusion
