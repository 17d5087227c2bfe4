#include "geoposed/fusion/estimator.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string_view>

#include "geoposed/core/magnetic_model.hpp"
#include "geoposed/fusion/chi_square.hpp"
#include "geoposed/fusion/gnss_only_estimate.hpp"
#include "geoposed/fusion/gnss_position_update.hpp"
#include "geoposed/fusion/gnss_velocity_update.hpp"
#include "geoposed/fusion/mag_heading_update.hpp"
#include "geoposed/fusion/so3.hpp"
#include "geoposed/fusion/zero_velocity_update.hpp"

namespace geoposed::fusion {
namespace {

/// The rotation about W up that takes q_from's attitude nearest to q_to's: the yaw of
/// q_to q_from^-1 (exact when their tilts agree) [rad].
double yaw_between(const Eigen::Quaterniond& q_to, const Eigen::Quaterniond& q_from) {
  const Eigen::Matrix3d E = (q_to * q_from.conjugate()).toRotationMatrix();
  return std::atan2(E(1, 0), E(0, 0));
}

/// The gain projection of an unaligned start (FilterAux::yaw_held): every error but the
/// yaw (the body-frame rotation about world up) is corrected.
ErrorCovariance yaw_held_projection(const NominalState& x) {
  ErrorCovariance Pi = ErrorCovariance::Identity();
  const Eigen::Vector3d u = x.q_WB.conjugate() * Eigen::Vector3d::UnitZ();
  Pi.block<3, 3>(ErrorIndex::kTheta, ErrorIndex::kTheta) -= u * u.transpose();
  return Pi;
}

/// The initialiser's roll/pitch sigma for a moving start or one from the GSF is this times
/// InitialSigmas::roll_pitch_rad (the mean specific force holds walking accelerations).
constexpr double kMovingTiltSigmaFactor = 3.0;

/// Replaces the yaw of st by that of q_target (the rotation about W up between them) with
/// variance sigma^2 (roll and pitch kept).
/// q <- Rz(d) q = q Exp(d u), u = R^T e_z (world up in B).
///
/// A wrong yaw does not stay in the yaw: on a turn the filter explains the horizontal
/// acceleration it mispredicts, (Rz(psi) - I) a, with a tilt error that a gyro-bias error
/// holds in place (b_g = -w x tilt keeps a tilt fixed in B while B turns), and with the
/// accelerometer bias; all of them with the confident covariance they had under the wrong
/// yaw. Kept as they are, the next GNSS velocities turn the yaw back onto that solution
/// (YawReset test: ~30 deg from the GSF's yaw). So the reset re-initialises what a yaw
/// error is absorbed into, as the initialiser does for a moving start from the GSF: the
/// orientation gets the tilt sigma of a moving start (at least its current one) and the
/// GSF's yaw variance along u, uncorrelated from the other states (PX4's
/// uncorrelateQuatFromOtherStates); the gyro and accelerometer biases get at least their
/// initial sigmas and velocity and position the reset's (PX4 resets both to GNSS), each
/// uncorrelated. The means stay: they are the best guess there is.
///
/// An alignment (the yaw of an unaligned start: `alignment`) gets the same treatment. The
/// yaw was held out of the updates (FilterAux::yaw_held) and the biases' means are
/// body-frame quantities learned correctly under any yaw (they are kept, not rotated), but
/// on a turn the horizontal accelerations mis-rotated by a large yaw error still go into
/// the tilt and biases beyond what the linearised covariance says (found: keeping their
/// covariance at the alignment left 20-23 deg of yaw error on the GSF test circle).
///
/// `keep_others` (the magnetometer's alignment of an unaligned start): only the yaw is
/// replaced and decorrelated; tilt, velocity, biases and position keep their covariance.
/// The held yaw was projected out of every update (FilterAux::yaw_held) and the heading
/// that aligns is an absolute one; loosening the biases there (as for the GSF) made a car
/// with GGA only (no GNSS velocity) re-learn its accelerometer bias from heavily
/// de-weighted positions: 4 m/s of velocity error, its ZUPTs gated, 250 m off (street-drive
/// raw-iio tuning seed 7).
void reset_yaw(FilterState& st, const Eigen::Quaterniond& q_target, double sigma_rad,
               const YawResetTuning& c, const InitialSigmas& init, bool alignment,
               bool keep_others = false) {
  const double d = yaw_between(q_target, st.x.q_WB);
  const Eigen::Vector3d u = st.x.q_WB.conjugate() * Eigen::Vector3d::UnitZ();
  st.x.q_WB = (Eigen::AngleAxisd(d, Eigen::Vector3d::UnitZ()) * st.x.q_WB).normalized();
  const Eigen::Matrix3d Pi = Eigen::Matrix3d::Identity() - u * u.transpose();
  const Eigen::Matrix3d M = Pi * Eigen::AngleAxisd(-d, u).toRotationMatrix();
  (void)alignment;  // the same covariance treatment (below)
  if (keep_others) {
    // Orientation error in the new body frame: the tilt part carried over (rotated), the
    // yaw part (along u) replaced; the cross terms keep only their tilt part.
    ErrorCovariance G = ErrorCovariance::Identity();
    G.block<3, 3>(ErrorIndex::kTheta, ErrorIndex::kTheta) = M;
    st.P = (G * st.P * G.transpose()).eval();
    st.P.block<3, 3>(ErrorIndex::kTheta, ErrorIndex::kTheta) += sigma_rad * sigma_rad * u * u.transpose();
    symmetrize(st.P);
    return;
  }
  // The world-frame tilt error is unchanged by the rotation about W's up, so the current
  // tilt covariance in the new body frame is Pi Rot(-d u) P_theta Rot(-d u)^T Pi.
  const Eigen::Matrix3d P_tilt =
      M * st.P.block<3, 3>(ErrorIndex::kTheta, ErrorIndex::kTheta) * M.transpose();
  const double tilt_var =
      std::max(Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(P_tilt).eigenvalues().maxCoeff(),
               std::pow(kMovingTiltSigmaFactor * init.roll_pitch_rad, 2));
  ErrorCovariance& P = st.P;
  const auto uncorrelate = [&P](int first) {
    for (int i = first; i < first + 3; ++i) {
      const double var = P(i, i);
      P.row(i).setZero();
      P.col(i).setZero();
      P(i, i) = var;
    }
  };
  uncorrelate(ErrorIndex::kTheta);
  P.block<3, 3>(ErrorIndex::kTheta, ErrorIndex::kTheta) =
      tilt_var * Pi + sigma_rad * sigma_rad * u * u.transpose();
  const auto loosen = [&P, &uncorrelate](int first, double sigma) {
    uncorrelate(first);
    for (int i = first; i < first + 3; ++i) P(i, i) = std::max(P(i, i), sigma * sigma);
  };
  loosen(ErrorIndex::kBg, init.gyro_bias);
  loosen(ErrorIndex::kBa, std::max(c.accel_bias_sigma, init.accel_bias));
  loosen(ErrorIndex::kV, c.velocity_sigma_mps);
  // The height's correlation with the GNSS vertical error state is not the yaw's doing:
  // kept (the pair's block only gains variance on the diagonal, so P stays PSD).
  constexpr int kU = ErrorIndex::kP + 2, kC = ErrorIndex::kGnssBiasU;
  const double P_uc = P(kU, kC);
  loosen(ErrorIndex::kP, c.position_sigma_m);
  P(kU, kC) = P(kC, kU) = P_uc;
  symmetrize(st.P);
}

/// `d` with the configured gravity and its limits never below 3 sigma of the per-sample
/// sensor noise, so a noisy IMU at rest still counts as at rest.
StationaryDetectorConfig with_noise_floor(StationaryDetectorConfig d, const EstimatorConfig& c) {
  d.gravity_mps2 = c.gravity_mps2;
  const double rate = std::max(c.imu_rate_hz, 1.0);
  d.accel_std_max = std::max(d.accel_std_max, 3.0 * c.imu_noise.accel_noise * std::sqrt(rate));
  d.gyro_std_max = std::max(d.gyro_std_max, 3.0 * c.imu_noise.gyro_noise * std::sqrt(rate));
  return d;
}

StationaryDetectorConfig detector_config(const EstimatorConfig& c) {
  return with_noise_floor(c.zupt.detector, c);
}

InitializerConfig initializer_config(const EstimatorConfig& c) {
  InitializerConfig i = c.init;
  i.p_BA = c.p_BA;
  // (A raw magnetometer's samples reach the initialiser only once its online calibration
  // has converged: add_mag.)
  i.use_magnetometer = i.use_magnetometer && c.mag.enabled;
  // The unaligned start is for a heading that waits for its calibration; without a
  // magnetometer the filter still waits for the GSF (measured: starting unaligned there
  // ended the GSF test circle 8.6 deg off instead of 4.9; open).
  i.start_unaligned = i.start_unaligned && c.mag.enabled && c.mag.calibrate;
  i.still = with_noise_floor(i.still, c);
  return i;
}

}  // namespace

std::size_t Estimator::history_capacity(const EstimatorConfig& c) {
  const double n = c.history_s * std::max(c.imu_rate_hz, 1.0) * 1.25 + 16.0;
  return static_cast<std::size_t>(std::max(64.0, std::ceil(n)));
}

Estimator::Estimator(const EstimatorConfig& config)
    : config_(config),
      propagator_(config.imu_noise, config.gravity_mps2),
      detector_(detector_config(config)),
      initializer_(initializer_config(config)),
      history_(history_capacity(config)),
      mag_cal_(config.mag.calibration) {
  if (config_.mag.stored_calibration) {
    mag_cal_.set_prior(*config_.mag.stored_calibration);
  } else if (config_.mag.hard_iron_sigma_uT && *config_.mag.hard_iron_sigma_uT > 0.0) {
    // A sensor that says it is calibrated: b = 0 within that sigma, converged.
    MagCalibration declared;
    declared.hard_iron_cov =
        Eigen::Matrix3d::Identity() * std::pow(*config_.mag.hard_iron_sigma_uT, 2);
    declared.converged = true;
    mag_cal_.set_prior(declared);
  }
  queue_.reserve(config_.max_pending + 256);
  for (int dof = 1; dof <= 6; ++dof) {
    gate_gnss_pos_[dof] = gate(config_.gating.gnss_position, dof);
    gate_gnss_vel_[dof] = gate(config_.gating.gnss_velocity, dof);
    gate_pose_[dof] = gate(config_.gating.pose, dof);
  }
  gate_mag_ = gate(config_.gating.mag_heading, 1);
  gate_zupt_ = gate(config_.gating.zupt, 3);
  zero_rate_sigma_ = config_.imu_noise.gyro_noise * std::sqrt(std::max(config_.imu_rate_hz, 1.0));
  field_norm_uT_ = config_.mag.field_norm_uT;
  field_incl_rad_ = config_.mag.field_inclination_rad;
}

double Estimator::gate(double probability, int dof) const {
  if (!(probability > 0.0) || probability >= 1.0) return 0.0;
  return chi_square_quantile(probability, dof);
}

// ---------------------------------------------------------------------------------------
// Inputs

bool Estimator::imu_sane(const ImuSample& s) {
  if (!s.w_B.allFinite() || !s.a_B.allFinite()) {
    ++counters_.imu_dropped_non_finite;
    return false;
  }
  if (s.w_B.norm() > config_.imu_sanity.max_gyro_rad_s ||
      s.a_B.norm() > config_.imu_sanity.max_accel_mps2) {
    ++counters_.imu_dropped_absurd;
    return false;
  }
  if (last_imu_ && s.t_ns <= last_imu_->t_ns) {
    ++counters_.imu_dropped_time;
    return false;
  }
  if (last_imu_ && to_seconds(s.t_ns - last_imu_->t_ns) > config_.imu_sanity.max_gap_s) {
    if (++consecutive_gaps_ < config_.imu_sanity.accept_gap_after) {
      ++counters_.imu_dropped_gap;
      return false;
    }
    ++counters_.imu_gaps_accepted;
  }
  consecutive_gaps_ = 0;
  return true;
}

void Estimator::add_imu(const ImuSample& s) {
  if (!imu_sane(s)) return;
  ++counters_.imu_used;
  const bool at_rest = detector_.add(s);
  if (!running()) {
    last_imu_ = s;
    if (std::optional<FilterState> st = initializer_.try_initialise(s, detector_)) {
      yaw_aligned_ = initializer_.aligned();
      start(*st, s);
      seed_from_initial_fix(*initializer_.last_fix());
      init_method_ = initializer_.method();
      if (!field_norm_uT_) field_norm_uT_ = initializer_.field_norm_uT();
      if (!field_incl_rad_) field_incl_rad_ = initializer_.field_inclination_rad();
    }
    return;
  }
  bool zupt = false;
  if (config_.zupt.enabled && at_rest && !moving_zupt_veto(s.t_ns)) {
    const DurationNs period = from_seconds(1.0 / std::max(config_.zupt.max_rate_hz, 1e-3));
    if (!last_zupt_t_ || s.t_ns - *last_zupt_t_ >= period) {
      zupt = true;
      last_zupt_t_ = s.t_ns;
    }
  }
  advance(s, zupt);
  last_imu_ = s;
  // The GSF's IMU corrected by the filter's biases as they are at rest (the ZUPT and
  // zero-rate updates just applied observe them directly). In motion the biases take up
  // what a held or wrong yaw mispredicts (measured on square-walk car: the vertical
  // axis's gyro bias 0.4-1.0 deg/s off at the alignment, and a bank fed it aligned 20-50
  // deg off where the true bias gives 0-3; YawReset test: a filter 60 deg off fed the
  // bank a bias that kept it from ever becoming confident): they would make the bank
  // share the filter's error, the one thing it is there to detect.
  if (zupt)
    initializer_.set_gsf_bias(history_.back().state.x.b_g, history_.back().state.x.b_a);
  initializer_.add_imu_after_init(s);
  if (yaw_aligned_) {
    check_yaw_reset();
  } else {
    check_yaw_alignment();
  }
  prune();
}

bool Estimator::moving_zupt_veto(TimestampNs t) const {
  const ZuptTuning& z = config_.zupt;
  const DurationNs window = from_seconds(z.moving_window_s);
  if (gnss_moving_t_ && t - *gnss_moving_t_ <= window && *gnss_moving_t_ - t <= window) return true;
  if (last_gnss_velocity_t_ && t - *last_gnss_velocity_t_ <= window) return false;  // GNSS: at rest
  return history_.back().state.x.v_WB.head<2>().norm() > z.moving_speed_filter_mps;
}

void Estimator::check_yaw_reset() {
  // PX4 EKF2 (resetYawToEKFGSF / isYawFailure): the GSF must be active and confident, the
  // filter's yaw off by more than 25 deg and beyond both sigmas; here also for persist_s
  // of GSF updates (PX4 waits for 1 s of failing velocity fusion), not while accepted
  // magnetometer headings confirm the filter (heading_confirms_streak: PX4's GNSS fusion
  // does not fail then), at most max_resets times, min_interval_s apart.
  const YawResetTuning& c = config_.yaw_reset;
  const YawGsf& gsf = initializer_.gsf();
  if (!c.enabled || !gsf.started() || gsf.updates() == gsf_updates_checked_) return;
  gsf_updates_checked_ = gsf.updates();  // once per GSF update
  const FilterState& st = history_.back().state;
  const double sigma_gsf = gsf.yaw_sigma();
  const double yaw_f = yaw_of(st.x.q_WB);
  const Eigen::Quaterniond q_g = gsf.q_WB();
  const double yaw_g = yaw_of(q_g);
  const double sigma_f = std::sqrt(std::max(yaw_variance(st), 0.0));
  const double diff = std::fabs(yaw_between(q_g, st.x.q_WB));
  const bool heading_confirms = c.heading_confirms_streak > 0 &&
                                history_.back().aux.mag_heading_streak >= c.heading_confirms_streak;
  const bool failure = gsf.updates() >= c.min_gsf_updates && sigma_gsf < c.max_gsf_sigma_rad &&
                       diff > c.min_difference_rad &&
                       diff > c.n_sigma * std::sqrt(sigma_f * sigma_f + sigma_gsf * sigma_gsf) &&
                       !heading_confirms;
  if (!failure) {
    yaw_failure_since_.reset();
    return;
  }
  if (!yaw_failure_since_) yaw_failure_since_ = st.x.t_ns;
  if (to_seconds(st.x.t_ns - *yaw_failure_since_) < c.persist_s) return;
  if (counters_.yaw_resets >= static_cast<std::uint64_t>(std::max(c.max_resets, 0))) return;
  if (last_yaw_reset_ && to_seconds(st.x.t_ns - last_yaw_reset_->t_ns) < c.min_interval_s) return;
  YawResetEvent ev;
  ev.t_ns = st.x.t_ns;
  ev.yaw_before_rad = yaw_f;
  ev.yaw_after_rad = yaw_g;
  ev.sigma_filter_rad = sigma_f;
  ev.sigma_gsf_rad = sigma_gsf;
  last_yaw_reset_ = ev;
  yaw_failure_since_.reset();
  ++counters_.yaw_resets;
  // As PX4 does (mag_fault), the magnetometer heading stops: it is what put the yaw there
  // (or cannot keep it right). An online calibration that converges on new samples after
  // the reset brings it back.
  if (config_.mag.enabled) {
    mag_stopped_ = true;
    if (config_.mag.calibrate) {
      mag_cal_ = MagCalibrator(config_.mag.calibration);
      if (field_reference_ && config_.mag.field_prior) mag_cal_.set_reference(*field_reference_);
    }
  }
  Queued q;
  q.t_ns = st.x.t_ns;
  q.m = YawReset{q_g, sigma_gsf, false};
  enqueue(std::move(q));
}

void Estimator::check_yaw_alignment() {
  // An unaligned start (InitializerConfig::start_unaligned, FilterAux::yaw_held): aligned
  // once a source knows the yaw: the calibrated magnetometer (its first usable heading
  // resets the yaw to its own; apply()) or the GSF, once confident: its
  // yaw replaces the filter's, as a reset that is no failure and not counted.
  const bool via_start = init_method_ == std::string_view("static-unaligned") ||
                         init_method_ == std::string_view("static-unaligned+mag");
  if (!history_.back().aux.yaw_held) {
    yaw_aligned_ = true;
    init_method_ = via_start ? "static-unaligned+mag" : "moving-unaligned+mag";
    return;
  }
  const YawGsf& gsf = initializer_.gsf();
  if (!gsf.started() || gsf.updates() == gsf_updates_checked_) return;
  gsf_updates_checked_ = gsf.updates();
  if (gsf.updates() < config_.yaw_reset.min_gsf_updates ||
      !(gsf.yaw_sigma() < config_.init.gsf_max_sigma_rad))
    return;
  Queued q;
  q.t_ns = history_.back().state.x.t_ns;
  q.m = YawReset{gsf.q_WB(), std::max(gsf.yaw_sigma(), config_.init.sigmas.yaw_gsf_min_rad),
                 true};
  enqueue(std::move(q));
  yaw_aligned_ = !history_.back().aux.yaw_held;
  if (yaw_aligned_) init_method_ = via_start ? "static-unaligned+gsf" : "moving-unaligned+gsf";
}

void Estimator::add_gnss(const GnssFix& fix) {
  ++counters_.gnss_fixes;
  // The World Magnetic Model at the first usable fix: the declination (when nothing else
  // gives one) and the field's reference of the calibration and the disturbance check.
  if (!model_field_done_ && (config_.mag.declination_from_model || config_.mag.field_from_model) &&
      std::isfinite(fix.position.latitude_deg) && std::isfinite(fix.position.longitude_deg) &&
      std::abs(fix.position.latitude_deg) <= 90.0) {
    model_field_done_ = true;
    const MagneticFieldModel wmm = MagneticFieldModel::wmm2025();
    const double year = fix.utc_unix_ns ? decimal_year_of_unix_ns(*fix.utc_unix_ns)
                                        : config_.mag.model_decimal_year.value_or(wmm.epoch());
    const double h = std::isfinite(fix.position.height_m) ? fix.position.height_m : 0.0;
    const MagneticElements field =
        wmm.field({fix.position.latitude_deg, fix.position.longitude_deg, h}, year);
    if (config_.mag.declination_from_model && !config_.declination_rad)
      model_declination_rad_ = field.declination_deg * (std::numbers::pi / 180.0);
    if (config_.mag.field_from_model && config_.mag.enabled) {
      field_reference_ = mag_field_reference(field, config_.mag.reference);
      if (config_.mag.field_prior) mag_cal_.set_reference(*field_reference_);
    }
  }
  const GnssConversion conv = convert_gnss_fix(fix, config_.world, config_.gnss);
  if (!conv.measurement) {
    ++counters_.gnss_rejected_quality;
    return;
  }
  add_gnss(*conv.measurement);
}

void Estimator::add_gnss(const GnssMeasurement& m) {
  if (m.magnetic_variation_rad) gnss_declination_rad_ = m.magnetic_variation_rad;
  initializer_.add_gnss(m);  // before and after initialisation: the yaw GSF
  // A horizontal velocity that says the body moves (its speed beyond moving_speed_mps + 3
  // sigma along the direction of travel): no ZUPT near this fix (moving_zupt_veto()).
  const auto note_if_moving = [&](const Eigen::Vector2d& v, const Eigen::Matrix2d& cov) {
    const double speed = v.norm();
    const double sigma = speed > 1e-9 ? std::sqrt(std::max(v.dot(cov * v), 0.0)) / speed : 0.0;
    if (std::isfinite(speed) && speed > config_.zupt.moving_speed_mps + 3.0 * sigma &&
        (!gnss_moving_t_ || m.t_ns > *gnss_moving_t_))
      gnss_moving_t_ = m.t_ns;
    return std::isfinite(speed);
  };
  if (m.velocity) {
    if (note_if_moving(m.velocity->v_WA.head<2>(), m.velocity->cov_W.topLeftCorner<2, 2>()) &&
        (!last_gnss_velocity_t_ || m.t_ns > *last_gnss_velocity_t_))
      last_gnss_velocity_t_ = m.t_ns;
  } else if (m.position.p_WA.head<2>().allFinite()) {
    // No velocity from the receiver: the displacement since the oldest fix within
    // displacement_max_s, at least displacement_min_s back (ZuptTuning).
    const ZuptTuning& z = config_.zupt;
    if (!recent_fixes_.empty() && m.t_ns <= recent_fixes_.back().t_ns) recent_fixes_.clear();
    while (!recent_fixes_.empty() &&
           to_seconds(m.t_ns - recent_fixes_.front().t_ns) > z.displacement_max_s)
      recent_fixes_.pop_front();
    if (!recent_fixes_.empty()) {
      const GnssMeasurement& f = recent_fixes_.front();
      const double dt = to_seconds(m.t_ns - f.t_ns);
      if (dt >= z.displacement_min_s)
        note_if_moving((m.position.p_WA - f.position.p_WA).head<2>() / dt,
                       (m.position.cov_W + f.position.cov_W).topLeftCorner<2, 2>() / (dt * dt));
    }
    recent_fixes_.push_back(m);
  }
  if (!running()) {
    ++counters_.measurements_before_init;
    if (!pre_init_fix_ || m.t_ns >= pre_init_fix_->t_ns) pre_init_fix_ = m;
    return;
  }
  Queued q;
  q.t_ns = m.t_ns;
  q.m = m;
  enqueue(std::move(q));
}

double Estimator::declination_for_mag() const {
  if (config_.declination_rad) return *config_.declination_rad;
  if (config_.mag.declination_from_gnss && gnss_declination_rad_) return *gnss_declination_rad_;
  if (model_declination_rad_) return *model_declination_rad_;
  return 0.0;
}

const char* Estimator::declination_source() const {
  if (config_.declination_rad) return "calibration";
  if (config_.mag.declination_from_gnss && gnss_declination_rad_) return "rmc";
  if (model_declination_rad_) return "wmm";
  return "none";
}

void Estimator::add_mag(const MagSample& m) {
  ++counters_.mag_samples;
  if (!m.m_B.allFinite()) {
    ++counters_.mag_rejected_non_finite;
    return;
  }
  if (!config_.mag.enabled) return;
  const bool calibrating = config_.mag.calibrate;
  if (!running()) {
    // The calibration runs before the filter does, its tilt from the mean specific force
    // (the detector's window; walking accelerations make it uncertain to ~0.1 rad).
    if (calibrating && detector_.mean_accel().norm() > 1.0 &&
        mag_cal_.add(m.m_B, detector_.mean_accel().normalized(), 0.1))
      ++counters_.mag_calibration_samples;
    ++counters_.measurements_before_init;
    if (calibrating && !mag_cal_.converged()) {
      ++counters_.mag_uncalibrated;
      return;
    }
    MagSample c = m;
    if (calibrating) c.m_B = mag_cal_.corrected(m.m_B);
    initializer_.add_mag(c, declination_for_mag());
    return;
  }
  // The attitude at the sample's own time: the newest entry at or before it. In time
  // order that is the newest entry; a sample that arrives behind a later IMU sample (live:
  // the drivers' threads race into one queue) gets the same one, so the calibration fit
  // and the measurement do not depend on the arrival order (docs/fusion.md, "Time").
  std::size_t at = history_.size() - 1;
  while (at > 0 && history_[at].imu.t_ns > m.t_ns) --at;
  const FilterState& st_at = history_[at].state;
  const Eigen::Vector3d up_B = st_at.x.q_WB.conjugate() * Eigen::Vector3d::UnitZ();
  if (calibrating) {
    const double tilt_sigma = std::sqrt(std::max(tilt_variance(st_at), 1e-6));
    const bool was_converged = mag_cal_.converged();
    if (mag_cal_.add(m.m_B, up_B, std::max(tilt_sigma, 0.01)))
      ++counters_.mag_calibration_samples;
    else if (was_converged && mag_cal_.last_disturbed())
      ++counters_.mag_calibration_disturbed;
    if (!mag_cal_.converged()) {
      ++counters_.mag_uncalibrated;
      return;
    }
    mag_stopped_ = false;  // a calibration from samples after the reset
  }
  if (mag_stopped_) {
    ++counters_.mag_after_yaw_reset;
    return;
  }
  const DurationNs period = from_seconds(1.0 / std::max(config_.mag.max_rate_hz, 1e-3));
  if (last_mag_t_ && m.t_ns - *last_mag_t_ < period && m.t_ns >= *last_mag_t_) {
    ++counters_.mag_skipped_rate;
    return;
  }
  last_mag_t_ = m.t_ns;
  Queued q;
  q.t_ns = m.t_ns;
  MagMeas mm;
  mm.z = MagHeadingMeasurement{m.t_ns, m.m_B, declination_for_mag()};
  if (calibrating) {
    const MagCalibration& cal = mag_cal_.calibration();
    mm.z.m_B = mag_cal_.corrected(m.m_B);
    mm.sigma_calibration_rad = mag_cal_.heading_sigma(up_B);
    mm.ref_norm_uT = cal.field_norm_uT;
    mm.ref_incl_rad = cal.field_inclination_rad;
    mm.calibration_cov = cal.hard_iron_cov;
    mm.calibration_rms_uT = cal.residual_rms_uT;
  } else {
    mm.ref_norm_uT = field_norm_uT_;
    mm.ref_incl_rad = field_incl_rad_;
  }
  if (field_reference_ && config_.mag.field_prior) mm.reference = field_reference_;
  if (config_.mag.field_norm_uT || config_.mag.field_inclination_rad) mm.reference.reset();
  if (config_.mag.field_norm_uT) mm.ref_norm_uT = config_.mag.field_norm_uT;
  if (config_.mag.field_inclination_rad) mm.ref_incl_rad = config_.mag.field_inclination_rad;
  q.m = mm;
  enqueue(std::move(q));
}

void Estimator::add_pose(const PoseMeasurement& m) {
  if (!running()) {
    ++counters_.measurements_before_init;
    return;
  }
  Queued q;
  q.t_ns = m.t_ns;
  q.m = m;
  enqueue(std::move(q));
}

void Estimator::initialise(const FilterState& state, const ImuSample& imu) {
  ImuSample s = imu;
  s.t_ns = state.x.t_ns;
  last_imu_ = s;
  yaw_aligned_ = true;
  start(state, s);
  initializer_.set_gsf_tilt(state.x.q_WB);
  init_method_ = "explicit";
}

void Estimator::seed_from_initial_fix(const GnssMeasurement& fix) {
  // The initial position is this fix's: it counts as the previous fix applied (the next
  // one is de-weighted for the time since it), and its height carried c_U.
  HistoryEntry& e = history_.back();
  e.aux.last_gnss_t_ns = fix.t_ns;
  if (fix.position.horizontal_only || !(config_.gnss.vertical_bias_fraction > 0.0)) return;
  const GnssErrorSplit split{config_.gnss.error_correlation_s,
                             config_.gnss.vertical_bias_fraction,
                             config_.gnss.vertical_bias_tau_s};
  seed_vertical_bias(e.state, vertical_bias_sigma(fix.position, split));
  e.aux.last_gnss_height_t_ns = fix.t_ns;
}

void Estimator::start(const FilterState& st, const ImuSample& imu) {
  history_.clear();
  HistoryEntry& e = history_.push_slot();
  e.imu = imu;
  e.state = st;
  e.state.x.t_ns = imu.t_ns;
  e.aux = FilterAux{};
  e.aux.yaw_held = !yaw_aligned_;
  e.zupt = false;
  e.zupt_outcome = e.zero_rate_outcome = Outcome::kNone;
  queue_.clear();
}

// ---------------------------------------------------------------------------------------
// Queue and history

std::size_t Estimator::entry_before(TimestampNs t) const {
  // Binary search over the ring for the last entry with t_k < t (the front is < t).
  std::size_t lo = 0, hi = history_.size();  // invariant: [lo] < t, [hi] >= t or hi = size
  while (hi - lo > 1) {
    const std::size_t mid = lo + (hi - lo) / 2;
    if (history_[mid].imu.t_ns < t) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return lo;
}

void Estimator::enqueue(Queued q) {
  if (q.t_ns <= history_.front().imu.t_ns) {
    ++counters_.measurements_too_old;
    return;
  }
  const TimestampNs now = history_.back().imu.t_ns;
  const auto by_time = [](const Queued& a, TimestampNs t) { return a.t_ns <= t; };
  if (q.t_ns > now) {
    const auto first_pending = std::partition_point(queue_.begin(), queue_.end(),
                                                    [&](const Queued& a) { return a.t_ns <= now; });
    if (static_cast<std::size_t>(queue_.end() - first_pending) >= config_.max_pending) {
      ++counters_.pending_dropped;
      return;
    }
  }
  q.seq = next_seq_++;
  const TimestampNs t = q.t_ns;
  // After every queued measurement with the same time: ties keep arrival order.
  const auto pos = std::partition_point(queue_.begin(), queue_.end(),
                                        [&](const Queued& a) { return by_time(a, t); });
  queue_.insert(pos, std::move(q));
  if (t <= now) {
    ++counters_.rewinds;
    reprocess_from(entry_before(t));
  }
}

void Estimator::advance(const ImuSample& s, bool zupt) {
  const HistoryEntry& prev = history_.back();
  FilterState st = prev.state;
  FilterAux aux = prev.aux;
  const ImuSample imu0 = prev.imu;
  HistoryEntry next;
  next.imu = s;
  next.zupt = zupt;
  process_interval(st, aux, imu0, s, &next, true, s.t_ns);
  next.state = st;
  next.aux = aux;
  history_.push_slot() = next;
}

void Estimator::reprocess_from(std::size_t k) {
  FilterState st = history_[k].state;
  FilterAux aux = history_[k].aux;
  for (std::size_t j = k + 1; j < history_.size(); ++j) {
    HistoryEntry& e = history_[j];
    process_interval(st, aux, history_[j - 1].imu, e.imu, &e, true, e.imu.t_ns);
    e.state = st;
    e.aux = aux;
    ++counters_.reprocessed_steps;
  }
}

void Estimator::prune() {
  // Measurements at or before the oldest entry can no longer be re-applied: final.
  const TimestampNs oldest = history_.front().imu.t_ns;
  const auto end = std::partition_point(queue_.begin(), queue_.end(),
                                        [&](const Queued& a) { return a.t_ns <= oldest; });
  if (end != queue_.begin()) queue_.erase(queue_.begin(), end);
}

void Estimator::process_interval(FilterState& st, FilterAux& aux, const ImuSample& imu0,
                                 const ImuSample& imu1, HistoryEntry* entry, bool record,
                                 TimestampNs stop_at) const {
  const TimestampNs end = std::min(imu1.t_ns, stop_at);
  auto it = std::partition_point(queue_.begin(), queue_.end(),
                                 [&](const Queued& a) { return a.t_ns <= imu0.t_ns; });
  ImuSample cur = imu0;
  for (; it != queue_.end() && it->t_ns <= end; ++it) {
    if (it->t_ns > cur.t_ns) {
      const ImuSample next = it->t_ns == imu1.t_ns ? imu1 : interpolate(imu0, imu1, it->t_ns);
      propagator_.propagate(st.x, st.P, cur, next);
      cur = next;
    }
    apply(st, aux, cur, *it, record);
  }
  if (cur.t_ns < end) {
    const ImuSample next = end == imu1.t_ns ? imu1 : interpolate(imu0, imu1, end);
    propagator_.propagate(st.x, st.P, cur, next);
    cur = next;
  }
  if (entry != nullptr && entry->zupt && end == imu1.t_ns) {
    const ErrorCovariance Pi_held = aux.yaw_held ? yaw_held_projection(st.x) : ErrorCovariance();
    const ErrorCovariance* held = aux.yaw_held ? &Pi_held : nullptr;
    const auto zv = linearize_zero_velocity(st.x, config_.zupt.sigma_v_mps);
    set_outcome(entry->zupt_outcome, to_outcome(ekf_update(st.x, st.P, zv, gate_zupt_, held)),
                counters_.zupt, record);
    if (config_.zupt.zero_rate) {
      const auto zr = linearize_zero_rate(st.x, imu1.w_B, zero_rate_sigma_);
      set_outcome(entry->zero_rate_outcome,
                  to_outcome(ekf_update(st.x, st.P, zr, gate_zupt_, held)), counters_.zero_rate,
                  record);
    }
  }
}

Outcome Estimator::to_outcome(const UpdateOutcome& u) {
  switch (u.status) {
    case UpdateStatus::kAccepted:
      return Outcome::kAccepted;
    case UpdateStatus::kRejectedGate:
      return Outcome::kGated;
    case UpdateStatus::kRejectedNumerics:
      break;
  }
  return Outcome::kNumerics;
}

void Estimator::set_outcome(Outcome& slot, Outcome value, UpdateCounters& c, bool record) const {
  if (!record) return;
  const auto counter = [&c](Outcome o) -> std::uint64_t* {
    switch (o) {
      case Outcome::kAccepted:
        return &c.accepted;
      case Outcome::kGated:
        return &c.rejected_gate;
      case Outcome::kNumerics:
        return &c.rejected_numerics;
      case Outcome::kForced:
        return &c.forced;
      case Outcome::kPrecheck:
        return &c.rejected_precheck;
      case Outcome::kNone:
        break;
    }
    return nullptr;
  };
  if (std::uint64_t* old = counter(slot)) --*old;
  if (std::uint64_t* now = counter(value)) ++*now;
  slot = value;
}

void Estimator::apply(FilterState& st, FilterAux& aux, const ImuSample& imu_now, const Queued& q,
                      bool record) const {
  if (const auto* g = std::get_if<GnssMeasurement>(&q.m)) {
    const bool force =
        config_.gating.gnss_force_after_rejections > 0 &&
        aux.gnss_consecutive_rejections >= config_.gating.gnss_force_after_rejections;
    // Time-correlated receiver error: fixes closer together than the error's correlation
    // time carry less than independent information; de-weight each (horizontally) by the
    // time since the previous fix applied, so that one correlation time counts about once.
    // (Applied in time order, also on re-processing, so arrival order does not matter.)
    // The vertical's correlated part is the state c_U instead (propagated here, to this
    // fix's time, since the last 3D fix; gnss_position_update.hpp).
    const GnssErrorSplit split{config_.gnss.error_correlation_s,
                               config_.gnss.vertical_bias_fraction,
                               config_.gnss.vertical_bias_tau_s};
    const auto since = [&](const std::optional<TimestampNs>& t0) -> std::optional<double> {
      if (!t0) return std::nullopt;
      return to_seconds(q.t_ns - *t0);
    };
    const GnssPositionMeasurement pos = white_part(g->position, since(aux.last_gnss_t_ns), split);
    aux.last_gnss_t_ns = q.t_ns;
    if (!g->position.horizontal_only && split.vertical_bias_fraction > 0.0) {
      propagate_vertical_bias(st, since(aux.last_gnss_height_t_ns),
                              vertical_bias_sigma(g->position, split), split.vertical_bias_tau_s);
      aux.last_gnss_height_t_ns = q.t_ns;
    }
    UpdateOutcome u;
    const ErrorCovariance Pi_held = aux.yaw_held ? yaw_held_projection(st.x) : ErrorCovariance();
    const ErrorCovariance* held = aux.yaw_held ? &Pi_held : nullptr;
    // Forcing after repeated rejections means the state, not the fix, is in doubt: the
    // position variance is first widened by the squared residual so that the fix can
    // move the estimate (the covariance stays honest about the jump).
    const auto widen = [&](const auto& lin) {
      if (!force) return;
      for (int i = 0; i < lin.r.size(); ++i)
        st.P(ErrorIndex::kP + i, ErrorIndex::kP + i) += lin.r(i) * lin.r(i);
    };
    if (pos.horizontal_only) {
      auto lin = linearize_gnss_position_horizontal(st.x, config_.p_BA, pos);
      widen(lin);
      u = ekf_update(st.x, st.P, lin, force ? 0.0 : gate_gnss_pos_[2], held);
    } else {
      auto lin = linearize_gnss_position(st.x, config_.p_BA, pos);
      widen(lin);
      u = ekf_update(st.x, st.P, lin, force ? 0.0 : gate_gnss_pos_[3], held);
    }
    Outcome o = to_outcome(u);
    if (o == Outcome::kGated) {
      ++aux.gnss_consecutive_rejections;
    } else if (o == Outcome::kAccepted) {
      if (force) o = Outcome::kForced;
      aux.gnss_consecutive_rejections = 0;
    }
    set_outcome(q.out1, o, counters_.gnss_position, record);
    if (g->velocity) {
      const GnssVelocityMeasurement& v = *g->velocity;
      UpdateOutcome uv;
      if (v.horizontal_only) {
        uv = ekf_update(st.x, st.P,
                        linearize_gnss_velocity_horizontal(st.x, config_.p_BA, imu_now.w_B, v),
                        gate_gnss_vel_[2], held);
      } else {
        uv = ekf_update(st.x, st.P, linearize_gnss_velocity(st.x, config_.p_BA, imu_now.w_B, v),
                        gate_gnss_vel_[3], held);
      }
      set_outcome(q.out2, to_outcome(uv), counters_.gnss_velocity, record);
    }
    return;
  }
  if (const auto* m = std::get_if<MagMeas>(&q.m)) {
    const Eigen::Vector3d m_W = st.x.q_WB * m->z.m_B;
    const double norm = m_W.norm();
    const double incl = std::atan2(-m_W.z(), m_W.head<2>().norm());
    // Against the calibration fit's apparent field (or the configured one) within the
    // tolerances, as before the first fix; from it on also the inclination against the
    // model's field, within what the reference's sigma, the calibration's uncertainty and
    // residual, the noise and the filter's tilt explain (MagTuning::disturbance_sigmas).
    // (The norm is checked against the fit only: a soft-iron scale moves the calibrated
    // norm off the model's, and the fit's radius has it.)
    bool norm_off = m->ref_norm_uT && std::fabs(norm - *m->ref_norm_uT) >
                                          config_.mag.norm_tolerance * *m->ref_norm_uT;
    bool incl_off = m->ref_incl_rad &&
                    std::fabs(incl - *m->ref_incl_rad) > config_.mag.inclination_tolerance_rad;
    if (m->reference) {
      const MagFieldReference& ref = *m->reference;
      const Eigen::Vector3d c_hat = m->z.m_B / std::max(m->z.m_B.norm(), 1e-9);
      const double noise2 = config_.mag.noise.sigma_field_uT * config_.mag.noise.sigma_field_uT +
                            m->calibration_rms_uT * m->calibration_rms_uT;
      // b's error normal to the field turns it, so does the tilt error.
      const double b_perp2 =
          std::max(m->calibration_cov.trace() - c_hat.dot(m->calibration_cov * c_hat), 0.0);
      const double tilt_var = std::max(tilt_variance(st), 0.0);
      const double n2 = std::max(norm * norm, 1.0);
      const double var_incl = ref.inclination_sigma_rad * ref.inclination_sigma_rad + tilt_var +
                              (b_perp2 + noise2) / n2;
      if (std::fabs(incl - ref.inclination_rad) >
          config_.mag.disturbance_sigmas * std::sqrt(var_incl))
        incl_off = true;
    }
    if (record) {
      const std::uint8_t now = (norm_off ? 1 : 0) | (incl_off ? 2 : 0);
      if (q.disturbed & 1) --counters_.mag_disturbed_norm;
      if (q.disturbed & 2) --counters_.mag_disturbed_inclination;
      if (now & 1) ++counters_.mag_disturbed_norm;
      if (now & 2) ++counters_.mag_disturbed_inclination;
      q.disturbed = now;
    }
    if (norm_off || incl_off) {
      set_outcome(q.out1, Outcome::kPrecheck, counters_.mag_heading, record);
      aux.mag_heading_streak = 0;
      return;
    }
    MagHeadingNoise noise = config_.mag.noise;
    noise.sigma_heading_rad = std::hypot(noise.sigma_heading_rad, m->sigma_calibration_rad);
    const auto lin = linearize_mag_heading(st.x, m->z, noise);
    if (!lin) {
      set_outcome(q.out1, Outcome::kNumerics, counters_.mag_heading, record);
      aux.mag_heading_streak = 0;
      return;
    }
    if (aux.yaw_held) {
      // The first calibrated heading of an unaligned start aligns it as the GSF does, by a
      // reset to the heading's yaw (with its sigma), not by an EKF update: the held yaw
      // may be anything up to 180 deg off, and a linearised update that large moved the
      // velocity and biases along their correlations with the yaw (square-walk raw-iio
      // tuning seed 6: a 180 deg alignment, then 3 m/s of velocity error, GNSS velocities
      // gated out and the position 46 m off with the yaw right).
      const double r = lin->r(0);  // measured minus predicted azimuth (clockwise)
      const Eigen::Quaterniond q_target =
          (Eigen::AngleAxisd(-r, Eigen::Vector3d::UnitZ()) * st.x.q_WB).normalized();
      reset_yaw(st, q_target, std::sqrt(lin->R(0, 0)), config_.yaw_reset, config_.init.sigmas,
                true, true);
      aux.yaw_held = false;
      set_outcome(q.out1, Outcome::kAccepted, counters_.mag_heading, record);
      aux.mag_heading_streak = 1;
      return;
    }
    const ErrorCovariance Pi = mag_gain_projection(st.x);
    const Outcome o = to_outcome(
        ekf_update(st.x, st.P, *lin, gate_mag_, config_.mag.yaw_only ? &Pi : nullptr));
    set_outcome(q.out1, o, counters_.mag_heading, record);
    aux.mag_heading_streak = o == Outcome::kAccepted ? aux.mag_heading_streak + 1 : 0;
    return;
  }
  if (const auto* y = std::get_if<YawReset>(&q.m)) {
    reset_yaw(st, y->q_WB_gsf, y->sigma_rad, config_.yaw_reset, config_.init.sigmas, y->alignment);
    if (y->alignment) aux.yaw_held = false;
    aux.mag_heading_streak = 0;
    return;
  }
  if (const auto* p = std::get_if<PoseMeasurement>(&q.m)) {
    UpdateOutcome u;
    if (p->has_orientation && p->has_position) {
      u = ekf_update(st.x, st.P, linearize_pose(st.x, *p), gate_pose_[6]);
    } else if (p->has_position) {
      u = ekf_update(st.x, st.P, linearize_pose_position(st.x, *p), gate_pose_[3]);
    } else if (p->has_orientation) {
      u = ekf_update(st.x, st.P, linearize_pose_orientation(st.x, *p), gate_pose_[3]);
    }  // neither: nothing to apply (kRejectedNumerics)
    set_outcome(q.out1, to_outcome(u), counters_.pose, record);
  }
}

// ---------------------------------------------------------------------------------------
// Queries

std::optional<FilterState> Estimator::state_at(TimestampNs t, double max_extrapolation_s) const {
  if (!running()) return std::nullopt;
  const HistoryEntry& last = history_.back();
  if (t == last.imu.t_ns) return last.state;
  if (t > last.imu.t_ns) {
    if (to_seconds(t - last.imu.t_ns) > max_extrapolation_s) return std::nullopt;
    FilterState st = last.state;
    ImuSample held = last.imu;
    held.t_ns = t;
    propagator_.propagate(st.x, st.P, last.imu, held);
    return st;
  }
  if (t < history_.front().imu.t_ns) return std::nullopt;
  if (t == history_.front().imu.t_ns) return history_.front().state;
  const std::size_t k = entry_before(t);
  if (history_[k + 1].imu.t_ns == t) return history_[k + 1].state;
  FilterState st = history_[k].state;
  FilterAux aux = history_[k].aux;
  process_interval(st, aux, history_[k].imu, history_[k + 1].imu, nullptr, false, t);
  return st;
}

bool Estimator::orientation_valid_at(TimestampNs t) const {
  if (!initialised()) return false;
  if (t >= history_.back().imu.t_ns) return true;
  if (t < history_.front().imu.t_ns) return !history_.front().aux.yaw_held;
  // The last entry at or before t (an alignment inside the interval after it counts
  // from the next entry: at most one IMU period conservative).
  std::size_t k = entry_before(t);
  if (k + 1 < history_.size() && history_[k + 1].imu.t_ns == t) ++k;
  return !history_[k].aux.yaw_held;
}

PoseEstimate Estimator::to_pose_estimate(const FilterState& s, bool initialised) {
  PoseEstimate e;
  e.t_ns = s.x.t_ns;
  e.frame = PoseFrame::kBody;
  e.source = PoseSource::kFilter;
  e.p_WX = s.x.p_WB;
  e.q_WX = s.x.q_WB;
  e.v_WX = s.x.v_WB;
  e.covariance = s.P.topLeftCorner<6, 6>();
  e.v_covariance = s.P.block<3, 3>(ErrorIndex::kV, ErrorIndex::kV);
  e.initialised = initialised;
  e.orientation_valid = initialised;
  return e;
}

std::optional<PoseEstimate> Estimator::position_estimate(std::optional<TimestampNs> t) const {
  if (initialised() && (!t || orientation_valid_at(*t))) return std::nullopt;
  if (running()) {  // unaligned: the filter's position and velocity, its orientation not
    const auto st = t ? state_at(*t) : std::optional<FilterState>(state());
    if (!st) return std::nullopt;
    return to_pose_estimate(*st, false);
  }
  if (!pre_init_fix_) return std::nullopt;
  return gnss_only_estimate(*pre_init_fix_, config_.p_BA);
}

PoseEstimate Estimator::pose_estimate() const {
  if (!initialised()) return PoseEstimate{};
  return to_pose_estimate(state(), true);
}

}  // namespace geoposed::fusion
