#pragma once
// ImuAttitude: the body's attitude q_G_B from the IMU alone, for SLAM without the
// filter's priors (vision-only start). G is gravity-aligned (z up, against gravity) with
// an arbitrary yaw: its z comes from the mean specific force of the first samples (the
// device taken to be about still, or not accelerating on average, over them), and the
// attitude then follows the integrated gyroscope (no bias estimated, so it drifts with
// the gyro bias). What SLAM uses it for: the gravity direction of its first keyframe (so
// the vision-only map's z is up) and the frame-to-frame rotation that seeds KLT; the
// vision-only poses themselves come from the images.
//
// Invariants: samples must come in time order (older ones are ignored); no attitude
// before `min_samples` samples; the gravity direction is fixed once the attitude is
// first available. A plain deterministic object.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <deque>
#include <optional>

#include "geoposed/core/samples.hpp"
#include "geoposed/core/time.hpp"

namespace geoposed::slam {

struct ImuAttitudeConfig {
  /// Samples averaged for the gravity direction (at most; fewer if a frame asks sooner).
  int gravity_samples = 100;
  /// No attitude before this many samples.
  int min_samples = 1;
  /// History kept for attitude_at() [ns].
  DurationNs history_ns = 2 * kNanosecondsPerSecond;
};

class ImuAttitude {
 public:
  explicit ImuAttitude(ImuAttitudeConfig config = {}) : config_(config) {}

  void add(const ImuSample& sample);
  /// q_G_B at t (interpolated between samples; the newest one's when t is later, the
  /// oldest kept when earlier). nullopt before min_samples samples, or with a
  /// non-finite or zero specific force. Fixes the gravity direction at its first success.
  std::optional<Eigen::Quaterniond> attitude_at(TimestampNs t);
  std::uint64_t samples() const { return samples_; }
  /// The mean specific force the gravity direction came from (B0 frame), once fixed.
  const std::optional<Eigen::Vector3d>& gravity_specific_force() const { return f_B0_; }

 private:
  struct Stamped {
    TimestampNs t_ns;
    Eigen::Quaterniond q_B0_B;  ///< attitude relative to the first sample's body frame
  };
  ImuAttitudeConfig config_;
  std::deque<Stamped> history_;
  std::optional<ImuSample> last_;
  Eigen::Quaterniond q_B0_B_ = Eigen::Quaterniond::Identity();
  Eigen::Vector3d f_sum_B0_ = Eigen::Vector3d::Zero();  ///< sum of R_B0_B a_B
  int f_count_ = 0;
  std::optional<Eigen::Vector3d> f_B0_;
  std::optional<Eigen::Quaterniond> q_G_B0_;
  std::uint64_t samples_ = 0;
};

}  // namespace geoposed::slam
