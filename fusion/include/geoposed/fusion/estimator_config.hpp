#pragma once
// Configuration of the estimator: sensor models from the session calibration plus the
// filter's tuning. Defaults are documented in docs/fusion.md ("Tuning").

#include <optional>

#include "geoposed/core/calibration.hpp"
#include "geoposed/core/geodesy.hpp"
#include "geoposed/fusion/gnss_measurement.hpp"
#include "geoposed/fusion/imu_propagator.hpp"
#include "geoposed/fusion/initializer.hpp"
#include "geoposed/fusion/mag_calibration.hpp"
#include "geoposed/fusion/mag_heading_update.hpp"
#include "geoposed/fusion/stationary_detector.hpp"

namespace geoposed::fusion {

/// Gate probabilities of the chi-square NIS test (the share of correct measurements
/// that pass); 0 disables the gate for that kind.
struct GatingConfig {
  double gnss_position = 0.999;
  double gnss_velocity = 0.999;
  double mag_heading = 0.99;
  double zupt = 0.9999;
  double pose = 0.999;
  /// After this many consecutive gated-out GNSS positions, the next one is applied
  /// ungated (recovery from an overconfident state); 0 never forces.
  int gnss_force_after_rejections = 10;
};

struct MagTuning {
  bool enabled = true;
  MagHeadingNoise noise;
  bool yaw_only = true;       ///< correct only yaw (mag_gain_projection)
  /// Samples closer than 1/rate to the last used are skipped: heading errors are
  /// correlated, and at 10 Hz the filter grew overconfident in its yaw.
  double max_rate_hz = 2.0;
  /// Disturbance check against the field seen at initialisation: reject a sample whose
  /// norm differs by more than this fraction, or whose inclination by more than this.
  /// (8%: a calibrated sensor's norm stays within a few percent; a facade's steel that
  /// turns the heading by 10-20 deg adds 10-20% in the canyon-outage scenario.)
  double norm_tolerance = 0.08;
  double inclination_tolerance_rad = 0.14;  ///< ~8 deg
  /// Reference field for the disturbance check when given (both override the model).
  std::optional<double> field_norm_uT;
  std::optional<double> field_inclination_rad;
  /// The World Magnetic Model's field at the first fix as the reference
  /// (mag_field_reference.hpp), with its sigmas (the model's and the local-anomaly
  /// allowance, `reference`): evaluated and reported (field_reference(), summary.json),
  /// and used as below with field_prior.
  bool field_from_model = true;
  /// Use the reference: as the prior of the online hard-iron fit's inclination and norm
  /// (the vertical hard iron of a device turned only about the vertical becomes
  /// observable) and in a second disturbance check on the inclination. Off by default:
  /// measured on held-out seeds 31-40 it did not improve the bench (canyon-outage: the
  /// declared sensor's fit became right, which ended the rejections main's wrong fit made
  /// by accident, and facade disturbances reached the heading, yaw 2.6 -> 3.7 deg;
  /// square-walk car: 10 -> 7 of 10 runs with a pose); docs/BENCHMARKS.md, "Issue 11 after
  /// session 10". Configuration `fusion.magnetometer.field_prior`.
  bool field_prior = false;
  MagFieldReferenceConfig reference;
  /// With the model's reference, a sample is also a disturbance when its inclination (to
  /// the filter's gravity) is further from the reference's than this many sigmas of the
  /// reference, the calibration's uncertainty and residual, the noise and the tilt.
  double disturbance_sigmas = 3.0;
  /// Use RMC's magnetic variation when the calibration has no declination.
  bool declination_from_gnss = true;
  /// Without either: the World Magnetic Model's declination (core/magnetic_model.hpp) at
  /// the first fix, on the fix's UTC date, else on `model_decimal_year`, else at the
  /// model's epoch (the declination changes by about 0.1 deg a year).
  bool declination_from_model = true;
  /// The date for the model when the fixes carry none (a GGA-only receiver): the daemon
  /// sets the host's date. [decimal year]
  std::optional<double> model_decimal_year;
  /// Estimate the hard iron online (mag_calibration.hpp) and use the heading only once
  /// that calibration has converged; until then yaw comes from the yaw GSF. For raw
  /// sensors (IIO on a board, near a car body). false (default): the samples are taken as
  /// calibrated, as phones deliver them. Not yet the default: on a straight street (the
  /// canyon-outage scenario) a calibrated sensor cannot show that it is, so the heading
  /// would wait until the first turn; a stored calibration (below) removes that wait once
  /// the service persists one (docs/fusion.md).
  bool calibrate = true;
  MagCalibrationConfig calibration;
  /// A stored calibration (the service's state directory) to start from; when it is
  /// converged the heading is used from the start (also to initialise).
  std::optional<MagCalibration> stored_calibration;
  /// The sensor is known to be hard-iron calibrated to this sigma per axis [uT] (a
  /// phone's OS-calibrated field; session.yaml `mag0.hard_iron_sigma_uT`, configuration
  /// `calibration.mag0.hard_iron_sigma_uT`): without a stored calibration the online
  /// fit starts converged from b = 0 with this covariance (its heading sigma in the
  /// heading noise). Absent (an independent session, a raw sensor): the heading waits
  /// for a converged fit.
  std::optional<double> hard_iron_sigma_uT;
};

struct ZuptTuning {
  bool enabled = true;
  StationaryDetectorConfig detector;
  double sigma_v_mps = 0.02;
  bool zero_rate = true;      ///< also the zero-angular-rate update of the gyro bias
  double max_rate_hz = 10.0;  ///< at most this many ZUPTs per second
  /// A car cruising on a smooth road looks at rest to the IMU (no vibration, |f| = g, no
  /// rotation): no ZUPT while the newest GNSS velocity (within moving_window_s) shows a
  /// horizontal speed above this + 3 sigma, or, without one, while the filter's own
  /// horizontal speed is above moving_speed_filter_mps (measured: ZUPTs at 8 m/s zeroed
  /// the velocity of street-drive's car, which then gated the GNSS and ran 50-150 m off).
  double moving_speed_mps = 0.5;
  double moving_window_s = 1.5;
  double moving_speed_filter_mps = 1.0;
  /// A receiver that sends no velocity (GGA only): the displacement between its fixes
  /// over at least displacement_min_s (up to displacement_max_s) says "moving" when its
  /// speed is above moving_speed_mps + 3 sigma (sigma from the two fixes' covariances:
  /// conservative, their correlated errors cancel in the difference). Without it the
  /// filter's own speed decides, and a filter whose velocity has gone wrong zeroes it for
  /// good (street-drive car, GGA only, held-out seed 22: 2 m/s against a true 8 m/s after
  /// the turn, ZUPTs from then on at 8 m/s, velocity NEES 10^6).
  double displacement_min_s = 1.5;
  double displacement_max_s = 5.0;
};

/// Reset of the running filter's yaw from the yaw GSF (PX4 EKF2's resetYawToEKFGSF, its
/// emergency yaw reset): when the GSF is confident and the two yaws disagree beyond their
/// combined sigmas and beyond PX4's 25 deg, the filter's yaw (and its variance) is
/// replaced by the GSF's. A wrong yaw (a raw magnetometer, a wrong initial assumption) is
/// otherwise never corrected: the EKF's linearisation cannot pull a yaw back from tens of
/// degrees, and a confident wrong heading keeps it there. As in PX4, the magnetometer
/// heading stops after a reset (it would drag the yaw back) unless an online calibration
/// converges afterwards, and at most max_resets happen.
struct YawResetTuning {
  bool enabled = true;
  double max_gsf_sigma_rad = 0.26;  ///< ~15 deg (EKFGSF_yaw_err_max): the GSF must be this sure
  double n_sigma = 3.0;              ///< |yaw_filter - yaw_gsf| > n sqrt(s_f^2 + s_gsf^2)
  double min_difference_rad = 0.436;  ///< ... and more than 25 deg (PX4's isYawFailure)
  /// ... for this long (every GSF update in between agreeing), so that one GSF update
  /// after a gait transient does not reset (PX4: EKFGSF_reset_delay, 1 s, with failing
  /// velocity fusion).
  double persist_s = 2.0;
  /// ... and not while the magnetometer confirms the filter's yaw: this many heading
  /// updates in a row accepted by the gate (at 2 Hz, 2.5 s of agreement; 0: never
  /// vetoed). PX4 resets only when its GNSS fusion fails, which a converged magnetometer
  /// prevents; here the GNSS innovations cannot say it (a filter 60 deg off on a steady
  /// circle has a velocity NIS of about 1 per dof: tilt and biases absorb it), so the
  /// absolute heading does. A GSF whose own gyro bias is off drifts from a right filter
  /// (square-walk raw-iio seed 26: the GSF 50 deg off at sigma 13 deg reset a filter
  /// that 97 accepted headings of a converged calibration held within 5 deg).
  int heading_confirms_streak = 5;
  double min_interval_s = 5.0;        ///< between resets
  int max_resets = 3;                 ///< per session (PX4: EKFGSF_reset_count_limit)
  int min_gsf_updates = 10;           ///< GNSS velocities the GSF has used
  /// After a reset the accelerometer bias learned under the wrong yaw is in doubt: its
  /// variance is raised to at least this (and its correlations dropped).
  double accel_bias_sigma = 0.05;
  /// ... and so are the velocity and position (PX4 resets both to GNSS): their variances
  /// are raised to at least these.
  double velocity_sigma_mps = 0.5;
  double position_sigma_m = 3.0;
};

struct ImuSanity {
  double max_gyro_rad_s = 35.0;   ///< |w| above: sample dropped (~2000 deg/s)
  double max_accel_mps2 = 160.0;  ///< |a| above: dropped (~16 g)
  double max_gap_s = 1.0;         ///< a forward time jump larger than this is dropped ...
  int accept_gap_after = 3;       ///< ... unless this many consecutive samples jump
};

struct EstimatorConfig {
  /// W: ENU at the session origin (the pipeline sets it from the session or first fix).
  EnuFrame world{Geodetic{}};
  ImuNoiseDensities imu_noise;
  double imu_rate_hz = 200.0;  ///< nominal, for per-sample noise in the zero-rate update
  Eigen::Vector3d p_BA = Eigen::Vector3d::Zero();  ///< GNSS antenna in B (p_imu_antenna)
  std::optional<double> declination_rad;           ///< from the calibration / config
  double gravity_mps2 = kStandardGravity;

  InitializerConfig init;  ///< its p_BA is overwritten with the one above
  GnssTuning gnss;
  MagTuning mag;
  ZuptTuning zupt;
  GatingConfig gating;
  YawResetTuning yaw_reset;
  ImuSanity imu_sanity;

  double history_s = 2.0;         ///< how late a measurement may arrive
  std::size_t max_pending = 256;  ///< measurements waiting for IMU to reach their time

  /// Sensor models from a session's calibration (IMU densities and rate, lever arm,
  /// declination); tuning stays at its defaults.
  static EstimatorConfig from_calibration(const SessionCalibration& calibration,
                                          const EnuFrame& world);
};

}  // namespace geoposed::fusion
