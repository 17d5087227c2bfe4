#include "geoposed/fusion/mag_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

namespace geoposed::fusion {

MagCalibrator::MagCalibrator(const MagCalibrationConfig& config) : config_(config) {
  MagCalibration none;
  none.hard_iron_cov = Eigen::Matrix3d::Identity() * (config_.prior_sigma_uT * config_.prior_sigma_uT);
  set_prior(none);
}

void MagCalibrator::set_prior(const MagCalibration& c) {
  info_.setZero();
  rhs_.setZero();
  yy_ = 0.0;
  equations_ = 0;
  last_used_.reset();
  up_sum_.setZero();
  tilt_var_sum_ = 0.0;
  m_sum_.setZero();
  mm_sum_.setZero();
  prior_cov_ = c.hard_iron_cov;
  const Eigen::Matrix3d W = c.hard_iron_cov.inverse();
  info_.topLeftCorner<3, 3>() = W;
  rhs_.head<3>() = W * c.hard_iron_uT;
  yy_ = c.hard_iron_uT.dot(W * c.hard_iron_uT);
  // Very weak priors on k = F^2 - |b|^2 and Z_up keep the system regular before the
  // first samples; the first few samples determine both.
  info_(3, 3) = 1e-12;
  info_(4, 4) = 1e-8;
  cal_ = c;
  cal_.samples = 0;
  if (c.converged) {
    // A stored calibration counts as converged from the start; its samples are gone,
    // its covariance is the prior.
    cal_.converged = true;
  }
}

void MagCalibrator::set_reference(const MagFieldReference& r) {
  if (!(r.norm_uT > 0.0) || !(r.norm_sigma_uT > 0.0) || !(r.inclination_sigma_rad > 0.0) ||
      !std::isfinite(r.inclination_rad))
    return;
  reference_ = r;
  if (cal_.samples > 0) solve();
}

bool MagCalibrator::add(const Eigen::Vector3d& m_B, const Eigen::Vector3d& up_in,
                        double tilt_sigma_rad) {
  last_disturbed_ = false;
  if (!m_B.allFinite() || !up_in.allFinite() || up_in.norm() < 0.5) return false;
  const Eigen::Vector3d u = up_in.normalized();
  if (last_used_ && (m_B - *last_used_).norm() < config_.min_step_uT) return false;
  const bool have_fit = cal_.converged && cal_.field_norm_uT > 0.0;
  const Eigen::Vector3d c = m_B - cal_.hard_iron_uT;
  if (have_fit) {
    const double z_up = -cal_.field_norm_uT * std::sin(cal_.field_inclination_rad);
    const double gate = std::max(config_.gate_uT, 4.0 * cal_.residual_rms_uT);
    if (std::fabs(c.norm() - cal_.field_norm_uT) > gate || std::fabs(c.dot(u) - z_up) > gate) {
      last_disturbed_ = true;
      return false;  // a local disturbance, not the Earth's field
    }
  }
  const double F = cal_.field_norm_uT > 0.0 ? cal_.field_norm_uT : std::max(c.norm(), 20.0);
  // sphere: [2 m, 1, 0] x = |m|^2, sigma ~ 2 F sigma_uT
  Vec5 a1;
  a1 << 2.0 * m_B, 1.0, 0.0;
  const double s1 = 2.0 * F * config_.sigma_uT;
  const double y1 = m_B.squaredNorm();
  // tilt: [u, 0, 1] x = m.u, sigma^2 = sigma_uT^2 + (F tilt_sigma)^2
  Vec5 a2;
  a2 << u, 0.0, 1.0;
  const double s2 = std::hypot(config_.sigma_uT, F * tilt_sigma_rad);
  const double y2 = m_B.dot(u);
  info_ += a1 * a1.transpose() / (s1 * s1) + a2 * a2.transpose() / (s2 * s2);
  rhs_ += a1 * y1 / (s1 * s1) + a2 * y2 / (s2 * s2);
  yy_ += y1 * y1 / (s1 * s1) + y2 * y2 / (s2 * s2);
  equations_ += 2;
  last_used_ = m_B;
  up_sum_ += u;
  tilt_var_sum_ += tilt_sigma_rad * tilt_sigma_rad;
  m_sum_ += m_B;
  mm_sum_ += m_B * m_B.transpose();
  ++cal_.samples;
  solve();
  return true;
}

namespace {

using Vec5 = Eigen::Matrix<double, 5, 1>;
using Mat5 = Eigen::Matrix<double, 5, 5>;

/// The reference's priors, linearised at x0 = (b0, k0, Z0): its information and
/// right-hand side (g(x) ~ g(x0) + J (x - x0) = target).
/// - the inclination, scale-free: Z + sin(I) sqrt(k + |b|^2) = 0, i.e. the fit's vertical
///   field against its own sphere radius (a soft-iron scale changes both alike); sigma
///   R cos(I) sigma_I;
/// - the norm: k + |b|^2 = F^2, sigma 2 F hypot(sigma_F, scale_sigma F): the sensor's
///   scale (soft iron) is unknown within scale_sigma, so the norm pins it only that far.
void reference_terms(const MagFieldReference& r, double scale_sigma, const Vec5& x0, Mat5& info,
                     Vec5& rhs) {
  const double F = r.norm_uT, I = r.inclination_rad;
  const Eigen::Vector3d b0 = x0.head<3>();
  const double R0 = std::sqrt(std::max(x0(3) + b0.squaredNorm(), 1.0));
  // inclination
  Vec5 Ji;
  Ji << std::sin(I) * b0 / R0, std::sin(I) / (2.0 * R0), 1.0;
  const double gi = x0(4) + std::sin(I) * R0;
  const double si = std::max(R0 * std::cos(I) * r.inclination_sigma_rad, 1e-3);
  // norm
  Vec5 Jn;
  Jn << 2.0 * b0, 1.0, 0.0;
  const double sn = 2.0 * F * std::hypot(r.norm_sigma_uT, scale_sigma * F);
  const double tn = F * F + b0.squaredNorm();
  info = Ji * Ji.transpose() / (si * si) + Jn * Jn.transpose() / (sn * sn);
  rhs = Ji * (Ji.dot(x0) - gi) / (si * si) + Jn * tn / (sn * sn);
}

}  // namespace

void MagCalibrator::solve() {
  const Eigen::LDLT<Mat5> ldlt(info_);
  if (ldlt.info() != Eigen::Success) return;
  Vec5 x = ldlt.solve(rhs_);
  if (!x.allFinite()) return;
  // With a reference: Gauss-Newton on the samples plus the reference's prior (its F^2
  // term is linear in x only at a given b).
  Mat5 ref_info = Mat5::Zero();
  if (reference_) {
    Vec5 ref_rhs;
    for (int it = 0; it < 5; ++it) {
      reference_terms(*reference_, config_.scale_sigma, x, ref_info, ref_rhs);
      const Eigen::LDLT<Mat5> l(info_ + ref_info);
      if (l.info() != Eigen::Success) return;
      const Vec5 next = l.solve(rhs_ + ref_rhs);
      if (!next.allFinite()) return;
      const bool done = (next - x).norm() < 1e-6;
      x = next;
      if (done) break;
    }
    reference_terms(*reference_, config_.scale_sigma, x, ref_info, ref_rhs);
  }
  const double F2 = x(3) + x.head<3>().squaredNorm();
  if (!(F2 > 1.0)) return;
  // The samples' residual at x (x minimises it only without a reference; without one the
  // shorter form, so that a fit without a reference is bit for bit the earlier one).
  const double chi2 = reference_
                          ? std::max(yy_ - 2.0 * x.dot(rhs_) + x.dot(info_ * x), 0.0)
                          : std::max(yy_ - x.dot(rhs_), 0.0);
  const int dof = equations_ - 5;
  const double scale = dof > 0 ? std::max(1.0, chi2 / dof) : 1.0;
  // b's covariance from this run's samples (the fit's information without the prior's on
  // b, with the default weak prior instead, to keep it regular), scaled by their residual,
  // plus the reference's information: the unspread directions below are about these
  // samples; a stored calibration (the prior) is independent knowledge, combined afterwards.
  const double weak_var = config_.prior_sigma_uT * config_.prior_sigma_uT;
  const bool stored_prior = prior_cov_ != Eigen::Matrix3d::Identity() * weak_var;
  const Eigen::Matrix3d prior_info = prior_cov_.inverse();
  const Eigen::Matrix3d weak_info = Eigen::Matrix3d::Identity() / weak_var;
  Mat5 info_run = info_;
  if (stored_prior) info_run.topLeftCorner<3, 3>() += weak_info - prior_info;
  const Eigen::LDLT<Mat5> ldlt_run(reference_ ? Mat5(info_run / scale + ref_info) : info_run);
  if (ldlt_run.info() != Eigen::Success) return;
  const Mat5 cov = reference_ ? Mat5(ldlt_run.solve(Mat5::Identity()))
                              : Mat5(ldlt_run.solve(Mat5::Identity()) * scale);
  Eigen::Matrix3d cov_b = 0.5 * (cov.topLeftCorner<3, 3>() + cov.topLeftCorner<3, 3>().transpose());
  const double F = std::sqrt(F2);
  const double incl = std::asin(std::clamp(-x(4) / F, -1.0, 1.0));
  // Directions the samples do not spread along (module comment): b's variance there is
  // what the field-strength prior allows for the vertical field given the horizontal one,
  // or, near the mean up and with a reference, what the reference and the tilt allow.
  const double n = cal_.samples;
  const Eigen::Vector3d mean = m_sum_ / n;
  const Eigen::Matrix3d scatter = mm_sum_ / n - mean * mean.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(0.5 * (scatter + scatter.transpose()));
  const double min_var = std::pow(config_.min_spread_sigmas * config_.sigma_uT, 2);
  const double H = F * std::cos(incl);
  double unobservable_var = config_.prior_sigma_uT * config_.prior_sigma_uT;
  if (H < config_.field_max_uT) {
    const double z_lo = std::sqrt(std::max(config_.field_min_uT * config_.field_min_uT - H * H, 0.0));
    const double z_hi = std::sqrt(config_.field_max_uT * config_.field_max_uT - H * H);
    unobservable_var = (z_hi - z_lo) * (z_hi - z_lo) / 12.0;  // uniform over the range
  }
  const Eigen::Vector3d up_mean =
      up_sum_.norm() > 0.0 ? Eigen::Vector3d(up_sum_.normalized()) : Eigen::Vector3d::Zero();
  cal_.observable_axes = 0;
  for (int i = 0; i < 3; ++i) {
    if (es.eigenvalues()(i) >= min_var) {
      ++cal_.observable_axes;
      continue;
    }
    const Eigen::Vector3d e = es.eigenvectors().col(i);
    double floor_var = unobservable_var;
    const double c = std::fabs(e.dot(up_mean));
    if (reference_ && c > std::cos(25.0 * std::numbers::pi / 180.0)) {
      const double sz = reference_->vertical_sigma_uT();
      const double ref_var = (sz * sz + F * F * tilt_var_sum_ / n) / (c * c);
      floor_var = std::min(floor_var, ref_var);
      if (floor_var <= min_var) ++cal_.observable_axes;
    }
    cov_b += std::max(floor_var - e.dot(cov_b * e), 0.0) * e * e.transpose();
  }
  // With the prior's information (a stored calibration; none beyond the weak prior for a
  // fresh calibrator, for which this changes nothing).
  if (stored_prior) {
    const Eigen::Matrix3d info_b = cov_b.inverse() + prior_info - weak_info;
    cov_b = info_b.inverse();
    cov_b = 0.5 * (cov_b + cov_b.transpose());
  }
  cal_.field_determined = cal_.observable_axes == 3;
  cal_.field_referenced = reference_.has_value();
  cal_.hard_iron_uT = x.head<3>();
  cal_.hard_iron_cov = cov_b;
  cal_.field_norm_uT = F;
  cal_.field_inclination_rad = incl;
  cal_.residual_rms_uT = config_.sigma_uT * std::sqrt(scale);
  if (!cal_.converged && cal_.samples >= config_.min_samples && up_sum_.norm() > 0.0)
    cal_.converged = heading_sigma(up_sum_.normalized()) < config_.converged_heading_sigma_rad;
}

double MagCalibrator::heading_sigma(const Eigen::Vector3d& up_B) const {
  const double F = cal_.field_norm_uT;
  const double H = F * std::cos(cal_.field_inclination_rad);
  if (!(H > config_.min_horizontal_uT)) return M_PI;
  const Eigen::Vector3d u = up_B.normalized();
  const Eigen::Matrix3d Pi = Eigen::Matrix3d::Identity() - u * u.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(Pi * cal_.hard_iron_cov * Pi);
  const double lmax = std::max(es.eigenvalues().maxCoeff(), 0.0);
  return std::min(std::sqrt(lmax) / H, M_PI);
}

}  // namespace geoposed::fusion
