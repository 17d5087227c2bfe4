#pragma once
// Online hard-iron calibration of a magnetometer, with its uncertainty.
//
// Model: m_B = R^T m_W + b + n, with b the hard-iron offset (body frame), m_W the local
// Earth field and R = R(q_WB). Two constraints per sample need only the tilt (world up
// in B, u = R^T e_z), not the yaw that the magnetometer is meant to give:
//   sphere:  |m - b|^2 = F^2          ->  2 m.b + k = |m|^2,    k = F^2 - |b|^2
//   tilt:    (m - b).u = Z_up         ->  u.b + Z_up = m.u,     Z_up = m_W.z (< 0 north)
// Both are linear in x = (b, k, Z_up): a weighted least-squares fit of normal equations
// accumulated over samples, with a weak prior (b ~ 0 +- prior_sigma) so that directions
// the motion has not shown yet stay uncertain instead of singular. The covariance of b
// is the inverse information scaled by the residuals' chi-square per degree of freedom
// (at least 1). Samples are thinned (only when the measured vector has moved by
// min_step_uT since the last one used), because consecutive 50 Hz samples carry the same
// error; a sample that disagrees with a converged fit by more than gate_uT (a local
// disturbance: steel, a car) is not used.
//
// Observability: a direction of b is determined only if the samples' measured vectors
// spread along it by well more than their noise. Turning about one axis only (a walker,
// a car) puts the samples on a circle: b along that axis (the mean up), the field norm and
// the inclination are then not determined, and the linear fit along it is biased (the
// regressors carry the noise: errors in variables) while its information matrix looks
// confident. So the samples' scatter is kept, and along each of its eigenvectors whose
// spread is below min_spread_sigmas * sigma_uT the covariance of b gets the variance a
// field-strength prior allows (the Earth's field is field_min_uT..field_max_uT; with the
// horizontal field H, which the circle does determine, the vertical field and so b along
// that axis are known only within that range). observable_axes() says how many
// directions are determined, field_determined whether all three are.
//
// What matters for the heading is b's component normal to world up (an error along u
// only changes the vertical field, as long as the device stays at that tilt):
// heading_sigma() is that component's worst-case sigma over the horizontal field, at the
// given up (a device tilted away from the circle's axis sees the undetermined component
// too). converged() once it is below converged_heading_sigma_rad at the samples' mean up
// with enough samples: the heading may be used once the horizontal components it needs
// are known, before the vertical one is.
//
// The field's reference (set_reference, mag_field_reference.hpp: the World Magnetic Model's
// norm F and inclination I where the filter is, with their sigmas): priors on the fit's
// inclination, Z_up = -sin(I) |sphere radius| (scale-free: a soft-iron scale changes the
// vertical field and the radius alike), and on its norm, F^2 = k + |b|^2 within the
// reference's sigma and the unknown scale (scale_sigma), linearised at the current x
// (Gauss-Newton), added to the samples' normal equations at each solve. With them the tilt
// equation fixes b along the mean up (u.b = m.u - Z_up) without any rotation about a
// horizontal axis: a walker's vertical hard iron becomes observable. Along an unspread
// direction near the mean up the covariance is then floored at what the reference and
// the samples' tilt sigma allow, (sigma_Z^2 + (F sigma_tilt)^2) / cos^2 (the tilt error
// may be common to all samples, so it is not divided by their number), instead of the
// field-strength range; where that is within min_spread_sigmas * sigma_uT the direction
// counts as observable. Without a reference (no fix yet) the fit is as before.
//
// Soft iron is not estimated (a scale error of s between horizontal axes turns the
// heading by up to ~s/2 rad); it goes into the heading noise.
//
// A plain, deterministic value-holding object: MagCalibration is the value a service can
// persist and show; a calibrator can be seeded with one (prior).

#include <optional>

#include <Eigen/Core>

#include "geoposed/fusion/mag_field_reference.hpp"

namespace geoposed::fusion {

/// A magnetometer calibration and how good it is (a plain value to persist and show).
struct MagCalibration {
  Eigen::Vector3d hard_iron_uT = Eigen::Vector3d::Zero();  ///< b, subtracted from m_B
  Eigen::Matrix3d hard_iron_cov = Eigen::Matrix3d::Identity() * 1e4;  ///< [uT^2]
  double field_norm_uT = 0.0;          ///< |m_W| of the fit (0: unknown)
  double field_inclination_rad = 0.0;  ///< below the horizontal, positive north
  double residual_rms_uT = 0.0;        ///< of the field-norm residual over the fit
  int samples = 0;                     ///< thinned samples in the fit
  int observable_axes = 0;             ///< directions of b the samples' spread determines
  /// All three determined: field_norm_uT and field_inclination_rad are the Earth field's.
  /// Otherwise they are the fit's apparent values (self-consistent for the disturbance
  /// check at the tilts seen so far, not the true field).
  bool field_determined = false;
  bool converged = false;
  /// The fit used a field reference (the World Magnetic Model at the first fix).
  bool field_referenced = false;
};

struct MagCalibrationConfig {
  double sigma_uT = 1.0;        ///< per-sample model error (noise, soft iron, fields)
  double prior_sigma_uT = 100.0;
  double min_step_uT = 3.0;       ///< thinning: |m - m_last_used|
  int min_samples = 40;
  double converged_heading_sigma_rad = 0.035;  ///< ~2 deg
  /// Once converged: samples whose field-norm or tilt residual is larger are not used (a
  /// gate before convergence would lock in an early, poorly determined fit).
  double gate_uT = 6.0;
  double min_horizontal_uT = 5.0;
  /// A direction is determined when the samples' spread (std) along it is at least this
  /// many sigma_uT.
  double min_spread_sigmas = 3.0;
  /// Field-strength prior (the Earth's surface field): bounds b along a direction the
  /// samples do not determine.
  double field_min_uT = 22.0, field_max_uT = 67.0;
  /// With a field reference: how far the sensor's scale (soft iron; raw parts 0-15 %) may
  /// make the fit's sphere differ from the reference's norm (1 sigma, relative).
  double scale_sigma = 0.1;
};

class MagCalibrator {
 public:
  explicit MagCalibrator(const MagCalibrationConfig& config = {});
  /// Seeds the fit with a stored calibration (its covariance as the prior on b).
  void set_prior(const MagCalibration& c);
  /// The Earth field expected here (module comment); kept across set_prior. Invalid
  /// values (norm or a sigma not positive) are ignored.
  void set_reference(const MagFieldReference& r);
  const std::optional<MagFieldReference>& reference() const { return reference_; }

  /// A raw sample m_B [uT] and world up in B with its sigma [rad] (the filter's attitude;
  /// before the filter runs, the mean specific force with a large sigma). Returns true
  /// when the sample was used in the fit.
  bool add(const Eigen::Vector3d& m_B, const Eigen::Vector3d& up_B, double tilt_sigma_rad);

  const MagCalibration& calibration() const { return cal_; }
  /// The last add() refused its sample as a disturbance (beyond the converged fit's gate).
  bool last_disturbed() const { return last_disturbed_; }
  bool converged() const { return cal_.converged; }
  /// Worst-case heading sigma from b's uncertainty normal to up_B [rad].
  double heading_sigma(const Eigen::Vector3d& up_B) const;
  /// m_B with the hard iron removed.
  Eigen::Vector3d corrected(const Eigen::Vector3d& m_B) const { return m_B - cal_.hard_iron_uT; }

 private:
  void solve();

  using Vec5 = Eigen::Matrix<double, 5, 1>;
  using Mat5 = Eigen::Matrix<double, 5, 5>;
  MagCalibrationConfig config_;
  Mat5 info_ = Mat5::Zero();  ///< A^T W A (+ prior)
  Vec5 rhs_ = Vec5::Zero();   ///< A^T W y (+ prior)
  double yy_ = 0.0;           ///< y^T W y (+ prior)
  int equations_ = 0;
  std::optional<Eigen::Vector3d> last_used_;
  Eigen::Vector3d up_sum_ = Eigen::Vector3d::Zero();
  double tilt_var_sum_ = 0.0;  ///< of the used samples' tilt sigmas [rad^2]
  std::optional<MagFieldReference> reference_;
  bool last_disturbed_ = false;
  Eigen::Vector3d m_sum_ = Eigen::Vector3d::Zero();  ///< scatter of the used samples
  Eigen::Matrix3d mm_sum_ = Eigen::Matrix3d::Zero();
  /// The prior's covariance of b (a stored calibration, else prior_sigma_uT): the
  /// observability check is about this run's samples; a stored prior is combined with
  /// its result as independent knowledge (it keeps what it knew).
  Eigen::Matrix3d prior_cov_ = Eigen::Matrix3d::Identity() * 1e4;
  MagCalibration cal_;
};

}  // namespace geoposed::fusion
