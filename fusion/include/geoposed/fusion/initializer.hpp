#pragma once
// Initialisation of the filter state from the first measurements.
//
// Static (stationary detector at rest for static_min_s): roll and pitch from the mean
// specific force (gravity), yaw from the tilt-compensated magnetometer (declination
// applied); position from the latest GNSS fix through the lever arm; v = 0.
// Moving: the latest GNSS fix with speed >= moving_min_speed_mps gives velocity, and yaw
// comes from the magnetometer when one is used. Without it, yaw comes from the yaw
// Gaussian-sum filter (yaw_gsf.hpp: IMU + GNSS velocity, no assumption on how the device
// is held) once its sigma is below gsf_max_sigma_rad, moving or at rest; or, only when
// `assume_forward` is set, from the course, assuming the body axis `forward_B` points
// along the velocity. Roll/pitch from the mean specific force over the last window
// (motion accelerations average out), or the GSF's tilt when it supplies the yaw.
// Biases start at zero with the configured sigmas in both cases.

#include <deque>
#include <optional>

#include "geoposed/core/samples.hpp"
#include "geoposed/fusion/gnss_measurement.hpp"
#include "geoposed/fusion/state.hpp"
#include "geoposed/fusion/stationary_detector.hpp"
#include "geoposed/fusion/yaw_gsf.hpp"

namespace geoposed::fusion {

/// Attitude with yaw `yaw_rad` (ZYX, about W up, counter-clockwise from East) whose
/// roll and pitch make the specific force f_B point up: R^T (0,0,1) ~ f_B / |f_B|.
Eigen::Quaterniond attitude_from_gravity(const Eigen::Vector3d& f_B, double yaw_rad);
/// The yaw rotation psi (about W up) that makes az(Rz(psi) q_rp m_B) == declination.
double yaw_from_magnetometer(const Eigen::Quaterniond& q_rp, const Eigen::Vector3d& m_B,
                             double declination_rad);
/// The yaw that makes the horizontal projection of forward_B point along `course_rad`
/// (azimuth, clockwise from north).
double yaw_from_course(const Eigen::Quaterniond& q_rp, const Eigen::Vector3d& forward_B,
                       double course_rad);
/// Azimuth atan2(E, N) of a W vector.
inline double azimuth_of(const Eigen::Vector3d& v_W) { return std::atan2(v_W.x(), v_W.y()); }

struct InitialSigmas {
  double velocity_static_mps = 0.05;
  double roll_pitch_rad = 0.017;  ///< ~1 deg
  double yaw_mag_rad = 0.09;      ///< ~5 deg
  double yaw_course_rad = 0.17;   ///< ~10 deg
  double yaw_gsf_min_rad = 0.05;  ///< floor on the GSF's yaw sigma (~3 deg)
  /// The biases' priors: what the device declares (session.yaml or the configuration's
  /// `imu0.gyroscope_bias_sigma` / `accelerometer_bias_sigma`, EstimatorConfig::
  /// from_calibration), else the spread of the device population geoposed is meant for
  /// (issue 11: raw MEMS parts with per-axis turn-on biases up to 0.02 rad/s and 0.15
  /// m/s^2; a uniform spread's RMS, 0.02 / sqrt(3) and 0.15 / sqrt(3)). A prior tighter
  /// than the device makes a 3-4 sigma bias that the filter learns slowly and with the
  /// wrong sign in the vertical (docs/fusion.md, "The biases' priors").
  double gyro_bias = 0.0115;  ///< [rad/s]
  double accel_bias = 0.087;  ///< [m/s^2]
};

struct InitializerConfig {
  InitialSigmas sigmas;
  double static_min_s = 0.5;  ///< at rest at least this long (plus the window)
  /// "Held still" for a static start: the ZUPT detector's limits on the gyro reject a
  /// hand's tremor (a tablet held still turns by tenths of a degree at 0.1-2 Hz), which
  /// made every hand-held start a moving one with the gait in the gravity estimate (3.7
  /// deg tilt error on square-walk). Still enough to take gravity from the mean specific
  /// force is a quiet accelerometer over a longer window, whatever the tremor's rate.
  StationaryDetectorConfig still = {.window_s = 1.0,
                                    .accel_std_max = 0.08,
                                    .gyro_std_max = 0.1,
                                    .gyro_mean_max = 0.1,
                                    .accel_norm_tolerance = 0.3,
                                    .gravity_mps2 = 9.80665};
  double moving_min_speed_mps = 1.0;
  double max_fix_age_s = 1.0;  ///< the fix used must be this recent
  double max_mag_age_s = 0.5;
  bool use_magnetometer = true;
  YawGsfConfig gsf;
  double gsf_max_sigma_rad = 0.26;  ///< ~15 deg: the GSF's yaw is used below this
  bool assume_forward = false;      ///< allow yaw from the course along forward_B
  /// With no yaw source yet (no converged magnetometer calibration, the GSF not yet sure:
  /// a straight street), start the filter anyway, its yaw unaligned: the GSF's current
  /// mean with its sigma (at least gsf_max_sigma_rad; pi/sqrt(3), uniform over the
  /// circle, before the GSF has started). Position, velocity, tilt and the biases are
  /// then learned from the first fix on, and the estimator publishes no orientation until
  /// the yaw is aligned (Estimator::yaw_aligned). Methods "static-unaligned",
  /// "moving-unaligned". (Without it the filter waited for a turn: started late, it
  /// entered the canyon's outage with the gyro bias unlearned and diverged.)
  bool start_unaligned = true;
  Eigen::Vector3d forward_B = Eigen::Vector3d::UnitX();
  Eigen::Vector3d p_BA = Eigen::Vector3d::Zero();
};

/// Collects the latest measurements and produces the first FilterState when it can.
class Initializer {
 public:
  explicit Initializer(const InitializerConfig& config)
      : config_(config), gsf_(config.gsf), still_(config.still) {}

  void add_gnss(const GnssMeasurement& m);
  /// `declination_rad` as the estimator resolved it for this sample.
  void add_mag(const MagSample& m, double declination_rad);
  /// Attempts an initialisation at the time of `s` (the latest IMU sample), given the
  /// detector that has already seen `s` (at rest by it, or held still by
  /// InitializerConfig::still: gravity then comes from that detector's mean).
  std::optional<FilterState> try_initialise(const ImuSample& s, const StationaryDetector& det);

  /// How the last initialisation was done ("static-mag", "moving-mag", "moving-gsf",
  /// "static-gsf", "moving-course").
  const char* method() const { return method_; }
  /// Whether the last initialisation had a yaw source (false: start_unaligned).
  bool aligned() const { return aligned_; }
  /// Field norm [uT] and inclination [rad] (angle below horizontal) of the magnetometer
  /// at initialisation; the reference of the disturbance check.
  std::optional<double> field_norm_uT() const { return field_norm_; }
  std::optional<double> field_inclination_rad() const { return field_incl_; }

  /// After initialisation the estimator keeps the yaw GSF running (its yaw reset):
  /// IMU samples go to it through this (GNSS velocities still through add_gnss).
  void add_imu_after_init(const ImuSample& s) { gsf_.add_imu(s); }
  /// For an explicit initialisation: the GSF's tilt from the given attitude.
  void set_gsf_tilt(const Eigen::Quaterniond& q_WB) {
    if (!gsf_.tilt_set()) gsf_.set_tilt(q_WB.conjugate() * Eigen::Vector3d::UnitZ());
  }
  /// The running filter's IMU bias estimates, for the GSF (YawGsf::set_bias).
  void set_gsf_bias(const Eigen::Vector3d& b_g, const Eigen::Vector3d& b_a) {
    gsf_.set_bias(b_g, b_a);
  }
  const YawGsf& gsf() const { return gsf_; }
  /// The latest usable fix: after try_initialise() succeeded, the one whose position the
  /// state took (its error is in the initial position, and so correlated with later fixes).
  const std::optional<GnssMeasurement>& last_fix() const { return last_fix_; }

 private:
  InitializerConfig config_;
  std::optional<GnssMeasurement> last_fix_;
  YawGsf gsf_;
  StationaryDetector still_;  // InitializerConfig::still
  std::optional<MagSample> last_mag_;
  double last_declination_ = 0.0;
  const char* method_ = "";
  bool aligned_ = true;
  std::optional<double> field_norm_, field_incl_;
};

}  // namespace geoposed::fusion
