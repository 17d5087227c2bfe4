#pragma once
// The real-time estimator: an error-state EKF (IMU + GNSS + magnetometer + ZUPT +
// delayed poses) behind one plain object. No threads, no I/O: feed samples, ask for the
// state. Deterministic: the result is a function of the samples given; a measurement
// that arrives late (but within the history) yields exactly the same numbers as if it
// had arrived in time (docs/fusion.md, "Time").
//
// IMU samples must arrive in time order (others are dropped and counted); GNSS, mag and
// pose measurements may arrive late or ahead of the IMU. A measurement is applied at its
// own time: ahead of the IMU it waits; behind it, the filter rewinds to the history entry
// before it and re-propagates to the latest IMU sample.

#include <cstdint>
#include <deque>
#include <optional>
#include <variant>
#include <vector>

#include "geoposed/core/gnss_fix.hpp"
#include "geoposed/core/pose_estimate.hpp"
#include "geoposed/core/samples.hpp"
#include "geoposed/fusion/estimator_config.hpp"
#include "geoposed/fusion/history.hpp"
#include "geoposed/fusion/mag_calibration.hpp"
#include "geoposed/fusion/mag_field_reference.hpp"
#include "geoposed/fusion/pose_update.hpp"

namespace geoposed::fusion {

/// Outcome counts of one update kind. A measurement is counted once, by its latest
/// outcome (re-processing does not double count).
struct UpdateCounters {
  std::uint64_t accepted = 0;
  std::uint64_t rejected_gate = 0;  ///< NIS gate
  std::uint64_t rejected_numerics = 0;
  std::uint64_t forced = 0;             ///< applied ungated after repeated rejections
  std::uint64_t rejected_precheck = 0;  ///< failed a pre-check (magnetic disturbance)
};

struct EstimatorCounters {
  std::uint64_t imu_used = 0;
  std::uint64_t imu_dropped_non_finite = 0;
  std::uint64_t imu_dropped_absurd = 0;  ///< |w| or |a| beyond ImuSanity
  std::uint64_t imu_dropped_time = 0;    ///< time not after the previous sample
  std::uint64_t imu_dropped_gap = 0;     ///< forward jump beyond max_gap_s
  std::uint64_t imu_gaps_accepted = 0;
  std::uint64_t gnss_fixes = 0;             ///< fixes given to add_gnss
  std::uint64_t gnss_rejected_quality = 0;  ///< quality / hdop / satellites / no fix
  std::uint64_t mag_samples = 0;
  std::uint64_t mag_skipped_rate = 0;
  std::uint64_t mag_rejected_non_finite = 0;
  std::uint64_t mag_uncalibrated = 0;   ///< not used: the online calibration has not converged
  std::uint64_t mag_calibration_samples = 0;  ///< samples the online calibration used
  std::uint64_t measurements_too_old = 0;  ///< older than the history
  std::uint64_t measurements_before_init = 0;
  std::uint64_t pending_dropped = 0;
  std::uint64_t rewinds = 0;  ///< late measurements that caused re-processing
  std::uint64_t reprocessed_steps = 0;
  std::uint64_t yaw_resets = 0;  ///< the filter's yaw replaced by the yaw GSF's
  std::uint64_t mag_after_yaw_reset = 0;  ///< not used: a yaw reset stopped the heading
  /// Heading samples rejected as disturbed (mag_heading.rejected_precheck), by what was off:
  /// the calibrated field norm, its inclination to the filter's gravity (both may be).
  std::uint64_t mag_disturbed_norm = 0, mag_disturbed_inclination = 0;
  /// Samples the online calibration did not use because they disagree with its
  /// converged fit (a local disturbance).
  std::uint64_t mag_calibration_disturbed = 0;
  UpdateCounters gnss_position, gnss_velocity, mag_heading, zupt, zero_rate, pose;
};

/// The last yaw reset from the yaw GSF (for the daemon's log and status).
struct YawResetEvent {
  TimestampNs t_ns = 0;
  double yaw_before_rad = 0.0;  ///< the filter's yaw (ZYX, about W up)
  double yaw_after_rad = 0.0;   ///< the GSF's
  double sigma_filter_rad = 0.0, sigma_gsf_rad = 0.0;
};

class Estimator {
 public:
  explicit Estimator(const EstimatorConfig& config);

  /// IMU sample (in time order). Drives propagation and initialisation.
  void add_imu(const ImuSample& s);
  /// GNSS fix (may be late: t_ns before the latest IMU sample).
  void add_gnss(const GnssFix& fix);
  /// Already-converted GNSS measurement in W.
  void add_gnss(const GnssMeasurement& m);
  void add_mag(const MagSample& m);
  /// Generic delayed pose / position of a frame S on the body (SLAM).
  void add_pose(const PoseMeasurement& m);

  /// Initialises explicitly at x.t_ns (instead of the automatic initialiser); the next
  /// IMU sample must be at or after x.t_ns. The sample `imu` is the IMU reading at x.t_ns.
  void initialise(const FilterState& state, const ImuSample& imu);

  /// The filter runs and its yaw is aligned: the full pose is valid (what is published).
  bool initialised() const { return running() && yaw_aligned_; }
  /// The filter runs (from the first fix, InitializerConfig::start_unaligned), its yaw
  /// possibly not yet aligned: position, velocity, tilt and biases are being estimated.
  bool running() const { return !history_.empty(); }
  /// Whether the yaw has a source: a start from one, or since the alignment (the GSF
  /// confident, or the calibrated magnetometer's heading brought its sigma below
  /// gsf_max_sigma_rad).
  bool yaw_aligned() const { return yaw_aligned_; }
  /// The state at the latest IMU sample. Requires running().
  const FilterState& state() const { return history_.back().state; }
  /// The state at t within the history (propagated from the entry before t, with the
  /// measurements up to t), or up to max_extrapolation_s past the latest sample (IMU
  /// held). Empty outside.
  std::optional<FilterState> state_at(TimestampNs t, double max_extrapolation_s = 0.1) const;
  /// Whether the orientation of state_at(t) is aligned: initialised() and t at or after
  /// the alignment (the history entry at or before t no longer holds the yaw). A time
  /// before it (a GNSS fix or a frame older than the alignment, by its latency) has a
  /// state whose yaw is the unaligned one: no full pose may be published from it.
  bool orientation_valid_at(TimestampNs t) const;
  /// The pose estimate of B at the latest sample: p, q, v and the 6x6 [dp, dtheta] cov.
  PoseEstimate pose_estimate() const;
  /// Before initialised(): the body's position and velocity, orientation not valid.
  /// Not running yet: from the latest usable GNSS fix alone (gnss_only_estimate.hpp; its
  /// time is the fix's). Running unaligned (an unaligned start, yaw held until the
  /// calibrated heading or the GSF aligns it): the filter's own position and velocity at
  /// t (state_at(t); t empty: the latest sample), with their covariance; also once
  /// initialised for a t before the alignment (orientation_valid_at). Empty before the
  /// first fix and once initialised for a t after it (pose_estimate() has everything).
  std::optional<PoseEstimate> position_estimate(std::optional<TimestampNs> t = std::nullopt) const;
  static PoseEstimate to_pose_estimate(const FilterState& s, bool initialised);

  const EstimatorCounters& counters() const { return counters_; }
  /// The most recent yaw reset (counters().yaw_resets of them so far), if any.
  const std::optional<YawResetEvent>& last_yaw_reset() const { return last_yaw_reset_; }
  /// The yaw GSF that runs alongside (the reset's reference), for status and tests.
  const YawGsf& yaw_gsf() const { return initializer_.gsf(); }
  const EstimatorConfig& config() const { return config_; }
  /// How the filter was initialised ("static-mag", "moving-course", "explicit", ...;
  /// an unaligned start and its alignment: "moving-unaligned+gsf", "...+mag").
  const char* init_method() const { return init_method_; }
  /// The magnetometer calibration in use (online fit or stored) and its quality: the
  /// value a service persists across restarts and shows in its status.
  const MagCalibration& mag_calibration() const { return mag_cal_.calibration(); }
  /// The declination the magnetometer's heading is turned by [rad, east positive], and
  /// where it came from: "calibration" (session.yaml / configuration), "rmc" (the
  /// receiver's magnetic variation), "wmm" (the World Magnetic Model at the first fix) or
  /// "none" (0: no fix yet, and nothing else gave one).
  double declination_rad() const { return declination_for_mag(); }
  const char* declination_source() const;
  /// The Earth field the magnetometer is checked against (the World Magnetic Model at the
  /// first fix, MagTuning::field_from_model); empty before the first fix or when off.
  const std::optional<MagFieldReference>& field_reference() const { return field_reference_; }
  /// The chi-square gate for `dof` at probability p (cached for dof 1..6).
  double gate(double probability, int dof) const;
  /// IMU samples the history holds (history_s at imu_rate_hz, with a margin): state_at()
  /// and late measurements reach this many samples back from the newest.
  static std::size_t history_capacity(const EstimatorConfig& config);

 private:
  struct MagMeas {
    MagHeadingMeasurement z;  ///< m_B calibrated
    double sigma_calibration_rad = 0.0;  ///< heading sigma from the calibration's uncertainty
    std::optional<double> ref_norm_uT, ref_incl_rad;  ///< disturbance-check reference
    /// The model's reference instead (sigma-based check), with the calibration's b
    /// covariance and residual RMS at the time of the sample.
    std::optional<MagFieldReference> reference;
    Eigen::Matrix3d calibration_cov = Eigen::Matrix3d::Zero();
    double calibration_rms_uT = 0.0;
  };
  struct YawReset {
    /// The GSF's attitude at the reset time: the reset turns the filter's about W up by
    /// the yaw of q_WB_gsf q_WB^-1 (not by a difference of ZYX yaws, which a body x axis
    /// near vertical makes arbitrary when the two tilts differ slightly).
    Eigen::Quaterniond q_WB_gsf = Eigen::Quaterniond::Identity();
    double sigma_rad = 0.0;
    bool alignment = false;  ///< of an unaligned start (the biases keep their world effect)
  };
  struct Queued {
    TimestampNs t_ns = 0;
    std::uint64_t seq = 0;
    std::variant<GnssMeasurement, MagMeas, PoseMeasurement, YawReset> m;
    // Latest outcomes (bookkeeping, updated by const re-processing paths).
    mutable Outcome out1 = Outcome::kNone;  // GNSS position / mag / pose
    mutable Outcome out2 = Outcome::kNone;  // GNSS velocity
    mutable std::uint8_t disturbed = 0;     // mag: 1 norm, 2 inclination (latest)
  };

  void enqueue(Queued q);
  void advance(const ImuSample& s, bool zupt);
  void reprocess_from(std::size_t entry_index);
  /// Propagates `st` from imu0 towards imu1, applying the queued measurements with
  /// t in (imu0.t, end], end = min(imu1.t, stop_at), and the ZUPT of `entry` when end
  /// is imu1.t. `record` stores outcomes and counts (false for state_at queries).
  void process_interval(FilterState& st, FilterAux& aux, const ImuSample& imu0,
                        const ImuSample& imu1, HistoryEntry* entry, bool record,
                        TimestampNs stop_at) const;
  void apply(FilterState& st, FilterAux& aux, const ImuSample& imu_now, const Queued& q,
             bool record) const;
  void set_outcome(Outcome& slot, Outcome value, UpdateCounters& c, bool record) const;
  static Outcome to_outcome(const UpdateOutcome& u);
  bool imu_sane(const ImuSample& s);
  void start(const FilterState& st, const ImuSample& imu);
  /// After start() from the initialiser: the fix it took the position from (previous fix
  /// for the de-weighting; c_U's variance and its correlation with the height).
  void seed_from_initial_fix(const GnssMeasurement& fix);
  void prune();
  void check_yaw_reset();
  void check_yaw_alignment();
  double declination_for_mag() const;
  std::size_t entry_before(TimestampNs t) const;  ///< last entry with t_k < t (t > front)

  EstimatorConfig config_;
  ImuPropagator propagator_;
  StationaryDetector detector_;
  Initializer initializer_;
  RingBuffer<HistoryEntry> history_;
  std::vector<Queued> queue_;  // sorted by (t_ns, arrival)
  mutable EstimatorCounters counters_;
  std::uint64_t next_seq_ = 0;
  std::optional<ImuSample> last_imu_;
  int consecutive_gaps_ = 0;
  std::optional<TimestampNs> last_zupt_t_;
  /// The newest fix whose GNSS velocity (or, without one, displacement) says the body
  /// moves (horizontal speed beyond ZuptTuning::moving_speed_mps + 3 sigma): no ZUPT near
  /// it (moving_zupt_veto()).
  std::optional<TimestampNs> gnss_moving_t_;
  std::optional<TimestampNs> last_gnss_velocity_t_;  ///< of the newest GNSS velocity
  /// The fixes without a velocity of the newest ZuptTuning::displacement_max_s.
  std::deque<GnssMeasurement> recent_fixes_;
  bool moving_zupt_veto(TimestampNs t) const;
  std::optional<TimestampNs> last_mag_t_;
  std::optional<double> gnss_declination_rad_;
  std::optional<double> model_declination_rad_;  ///< the WMM's at the first fix
  bool model_field_done_ = false;                ///< the WMM evaluated (first usable fix)
  std::optional<MagFieldReference> field_reference_;  ///< its field, when used
  std::optional<double> field_norm_uT_, field_incl_rad_;
  const char* init_method_ = "";
  std::optional<YawResetEvent> last_yaw_reset_;
  std::optional<GnssMeasurement> pre_init_fix_;  ///< the latest fix before initialisation
  MagCalibrator mag_cal_;
  int gsf_updates_checked_ = 0;
  std::optional<TimestampNs> yaw_failure_since_;  ///< the GSF disagrees since then
  bool yaw_aligned_ = true;
  bool mag_stopped_ = false;  ///< a yaw reset stopped the heading (until a calibration converges)
  double zero_rate_sigma_ = 0.0;
  // Chi-square gates (index = dof, 1..6) at the configured probabilities; 0: no gate.
  double gate_gnss_pos_[7] = {}, gate_gnss_vel_[7] = {}, gate_mag_ = 0, gate_zupt_ = 0,
         gate_pose_[7] = {};
};

}  // namespace geoposed::fusion
