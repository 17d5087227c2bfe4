#pragma once
// Yaw from IMU and GNSS velocity alone: a Gaussian-sum filter (a bank of small EKFs, each
// started at a different yaw, weighted by how well it predicts the GNSS velocity), after
// PX4's EKFGSF_yaw. It needs no magnetometer and makes no assumption about how the device
// is mounted or held: whichever yaw makes the rotated accelerometer integrate to the
// velocity the receiver reports wins. It therefore needs motion with changes of velocity
// (starting, stopping, turning); at constant velocity yaw stays unobservable and the
// reported sigma stays large.
//
// Attitude: before the first velocity, one tilt estimate R_t (gyro integration from the
// first specific force, corrected towards gravity by a slow complementary gain; its yaw
// is arbitrary). The gyro and accelerometer are corrected by the biases set_bias() gives
// (the running filter's estimates, as PX4 passes its EKF's gyro bias to EKFGSF_yaw): an
// uncorrected gyro bias b holds the complementary tilt b / gain off (0.02 rad/s at
// 0.3/s: 3.8 deg), and a tilt error turns gravity into a horizontal acceleration that
// only a wrong yaw can explain. The correction towards gravity is de-weighted while the
// GNSS velocities say the body accelerates along its path (a car pulling away: the
// specific force is then not "up" and, at full gain, pulls the tilt 5-10 deg off within
// seconds); the centripetal part of a turn is modelled instead (below). The first velocity starts kModels models at R_k = Rz(psi_k) R_t, psi_k
// evenly spread; from then on each model integrates its own attitude, its tilt corrected
// towards gravity plus the centripetal acceleration of its own velocity. Each model is an
// EKF over (v_E, v_N, dpsi, b_up):
//   v <- v + dt * [R_k a_B]_EN,   R_k <- Rz(-b_up dt) R_k,   R_k <- Rz(dpsi) R_k at each update,
// updated by the GNSS (antenna) velocity East/North. Weights w_k ∝ w_k N(innovation; 0, S_k).
// b_up is the gyro's bias about W up that set_bias() left (the rate the yaw drifts at):
// the part of the bias along gravity is unobservable at rest without a heading, raw parts
// are off by 1-3 deg/s, and a hand-held device upright puts its x or y axis there (issue
// 11: square-walk raw-iio seed 26's bank drifted 1.5 deg/s and reset a right filter yaw).
// It is learned from the velocity changes of successive turns.
//
// Invariants: weights are non-negative and sum to 1 once started; q_WB() carries the weighted
// circular mean of the models' yaws, yaw_sigma() includes the spread of the models around it.
// A plain, deterministic object: the same calls give the same results.

#include <array>
#include <deque>
#include <optional>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "geoposed/core/samples.hpp"

namespace geoposed::fusion {

struct YawGsfConfig {
  double accel_noise_mps2 = 0.3;  ///< white specific-force noise incl. gait [m/s^2 /sqrt(Hz)]
  double yaw_noise_rad_s = 0.02;  ///< yaw random walk incl. gyro bias [rad/s /sqrt(Hz)]
  /// Initial sigma of b_up, the gyro bias about W up left after set_bias [rad/s] (0: the
  /// state is not estimated, as PX4's bank), and its random walk [rad/s /sqrt(s)].
  double yaw_rate_bias_sigma_rad_s = 0.01;
  double yaw_rate_bias_walk = 1e-4;
  double velocity_sigma_floor_mps = 0.3;  ///< added to the fix's sigma (latency, gait)
  double tilt_gain_per_s = 0.3;           ///< complementary tilt correction towards gravity
  /// Integral gain of the tilt correction [1/s^2] (Mahony's explicit complementary
  /// filter: b_tilt' = -k_i e): it learns the gyro bias normal to gravity that the
  /// proportional gain alone leaves as a tilt error b / k_p (0.02 rad/s at 0.3/s: 3.8 deg,
  /// i.e. 0.65 m/s^2 of gravity read as horizontal acceleration). 0.0225 = (k_p / 2)^2,
  /// critically damped. 0: off. Each model (and before the start the tilt-only attitude)
  /// has its own, de-weighted always by the longitudinal acceleration (k_a^2, as the
  /// proportional gain is once a bias is set: a car pulling away with an uncorrected gyro
  /// otherwise learned its acceleration as a bias, street-drive car yaw 2.3 -> 6.3 deg) and as
  /// (1 - |w_up| / tilt_bias_turn_limit_rad_s)^2 by the turn rate about W up, low-passed
  /// over tilt_bias_turn_tau_s: in a steady turn an integral makes every model's tilt agree
  /// with its own centripetal term, whatever its yaw, and the bank stops telling the models
  /// apart (the 90 s GSF test circle at 0.2 rad/s: yaw sigma 50 deg, weights frozen).
  double tilt_bias_gain_per_s2 = 0.0225;
  double tilt_bias_turn_limit_rad_s = 0.3;
  double tilt_bias_turn_tau_s = 2.0;
  /// The tilt gain falls as (1 - |a_l| / this)^2, to 0 at and above it [m/s^2], with a_l
  /// the horizontal acceleration the GNSS velocities show (over at least accel_window_s)
  /// less the centripetal part |w_z| |v| (which the correction models): the longitudinal.
  double tilt_accel_limit_mps2 = 1.5;
  double accel_window_s = 1.0;
  double gravity_mps2 = 9.80665;
  /// The bank runs this far behind the newest IMU sample, so that a GNSS velocity that
  /// arrives up to this late is applied at its own time.
  double max_delay_s = 0.5;
  /// A velocity more than this after the previous one (a GNSS outage) restarts the
  /// models' velocities from it (their yaws, yaw-rate biases and weights kept) instead of
  /// updating them: after an outage the velocity error is the IMU's drift integrated over
  /// it, not evidence for a yaw (street-drive's 25 s outage: the first velocity after it
  /// moved a car's confident bank 38-45 deg through its b_up, and the reset took a right
  /// filter there). 0: never.
  double max_velocity_gap_s = 3.0;
};

class YawGsf {
 public:
  static constexpr int kModels = 8;

  explicit YawGsf(const YawGsfConfig& config = {}) : config_(config) {}

  /// Sets the tilt from a mean specific force at rest or averaged over motion; the
  /// filter propagates only after this.
  void set_tilt(const Eigen::Vector3d& mean_f_B);
  bool tilt_set() const { return tilt_set_; }
  /// The IMU's biases (gyro [rad/s], accelerometer [m/s^2]), subtracted from every sample
  /// propagated from now on (samples already propagated keep the old ones).
  void set_bias(const Eigen::Vector3d& b_g, const Eigen::Vector3d& b_a);
  /// The horizontal acceleration the GNSS velocities show, |a_h| [m/s^2] (0 before two).
  double gnss_accel_mps2() const { return accel_h_; }

  /// Adds one IMU sample (increasing times); the bank propagates up to max_delay_s behind.
  void add_imu(const ImuSample& s);
  /// A horizontal velocity measurement at t_ns in W (East, North) [m/s] with its
  /// covariance; the bank first propagates to t_ns. The first one starts the bank.
  void add_velocity(TimestampNs t_ns, const Eigen::Vector2d& v_EN, const Eigen::Matrix2d& cov);

  bool started() const { return started_; }
  /// The weighted yaw of the body (ZYX yaw about W up, counter-clockwise from East).
  double yaw() const;
  /// Its standard deviation, including the spread of the models [rad].
  double yaw_sigma() const;
  /// The attitude q_WB with the estimated yaw, at the newest IMU sample.
  Eigen::Quaterniond q_WB() const;
  /// The weighted mean of the models' b_up (the gyro bias about W up beyond set_bias's)
  /// [rad/s]; 0 before the start.
  double yaw_rate_bias() const;
  const std::array<double, kModels>& weights() const { return weights_; }
  int updates() const { return updates_; }
  /// Velocities after a gap that restarted the models' velocities (max_velocity_gap_s).
  int velocity_restarts() const { return restarts_; }

 private:
  struct Model {
    Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();
    Eigen::Vector2d v = Eigen::Vector2d::Zero();
    double b_up = 0.0;  ///< gyro bias about W up [rad/s]
    Eigen::Vector3d b_tilt = Eigen::Vector3d::Zero();  ///< its tilt loop's integral (B)
    Eigen::Matrix4d P = Eigen::Matrix4d::Zero();  ///< over (v_E, v_N, yaw error, b_up error)
  };

  void propagate(const ImuSample& raw);
  ImuSample corrected(const ImuSample& s) const;
  /// The tilt loop's error e (B) and its proportional gain for one sample.
  struct TiltCorrection {
    Eigen::Vector3d e = Eigen::Vector3d::Zero();
    double gain = 0.0;
    double k_a = 0.0;  ///< the longitudinal-acceleration factor (1 none, 0 at the limit)
  };
  TiltCorrection tilt_correction(const Eigen::Quaterniond& q_WB, const Eigen::Vector2d* v_EN,
                                 const ImuSample& s) const;
  /// The gyro rate less the tilt loop's integral b_tilt, plus its proportional
  /// correction; advances b_tilt by the integral gain times `gate` (turn_gate()).
  Eigen::Vector3d tilt_corrected_rate(const Eigen::Quaterniond& q_WB, const Eigen::Vector2d* v_EN,
                                      const ImuSample& s, double dt, double gate,
                                      Eigen::Vector3d& b_tilt) const;
  /// The integral gain's factor from the low-passed turn rate (1 straight, 0 turning).
  double turn_gate() const;
  /// Propagates the shared tilt-only attitude q_t_ and its integral b_tilt_ by one sample.
  void propagate_tilt(const ImuSample& s, double dt);
  int best_model() const;
  double yaw_offset(int k, int ref) const;  ///< yaw of model k relative to model ref
  double mean_offset(int ref) const;        ///< weighted circular mean of those

  YawGsfConfig config_;
  bool tilt_set_ = false, started_ = false;
  /// R_t: the tilt-only attitude (before the start the bank's attitude; its yaw is
  /// arbitrary), and its tilt loop's integral, the gyro bias normal to gravity (B) that
  /// every model's rate is corrected by.
  Eigen::Quaterniond q_t_ = Eigen::Quaterniond::Identity();
  Eigen::Vector3d b_tilt_ = Eigen::Vector3d::Zero();
  std::optional<TimestampNs> last_t_;                        ///< of the last propagated sample
  std::deque<ImuSample> pending_;                            ///< newer samples, not yet propagated
  std::array<Model, kModels> models_{};
  std::array<double, kModels> weights_{};
  int updates_ = 0;
  std::optional<TimestampNs> last_velocity_t_;  ///< of the last velocity used
  int restarts_ = 0;
  Eigen::Vector3d b_g_ = Eigen::Vector3d::Zero(), b_a_ = Eigen::Vector3d::Zero();
  std::deque<std::pair<TimestampNs, Eigen::Vector2d>> recent_v_;  ///< velocities, newest last
  double accel_h_ = 0.0;  ///< GNSS horizontal acceleration (tilt de-weighting)
  double turn_rate_lp_ = 0.0;  ///< the tilt-only attitude's rate about W up, low-passed
  double speed_ = 0.0;    ///< GNSS horizontal speed of the newest velocity
};

}  // namespace geoposed::fusion
