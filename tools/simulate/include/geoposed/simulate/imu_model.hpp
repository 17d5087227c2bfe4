#pragma once
// IMU model: exact angular rate and specific force from the trajectory, plus white noise
// and bias random walk in Kalibr's continuous-time conventions.
//
// Discretisation at rate f = 1/dt (as Kalibr's imu.yaml documents):
//   white noise per sample:       sigma_d  = sigma_c * sqrt(f)      (noise_density)
//   bias random walk per sample:  sigma_bd = sigma_bc / sqrt(f)     (random_walk)
// Sample k reads w_B + b_g,k + n_g, f_B + b_a,k + n_a with f_B = R_WB^T (a_W - g_W),
// g_W = (0, 0, -gravity); then b_k+1 = b_k + sigma_bd * n. The world frame does not
// rotate (no Earth rate), as every VIO/fusion model of the project assumes.

#include <Eigen/Core>
#include <optional>

#include "geoposed/core/calibration.hpp"
#include "geoposed/core/samples.hpp"
#include "geoposed/simulate/rng.hpp"
#include "geoposed/simulate/trajectory.hpp"

namespace geoposed::simulate {

/// Scenario key `imu0`.
struct ImuConfig {
  /// What session.yaml's imu0 carries. The default sensor declares its bias spread
  /// (gyroscope_bias_sigma, accelerometer_bias_sigma) as a datasheet states it: wider than
  /// the draws below (2.5x and 1.7x), as a part's specification is against the parts
  /// made. Device profiles declare none: a raw part says nothing about its biases.
  ImuNoiseModel noise{200.0, 1.7e-4, 2.0e-5, 2.0e-3, 3.0e-4, 0.005, 0.05};
  double gravity_mps2 = 9.81;
  /// The sensor's white noise is this times the densities in `noise` (which session.yaml
  /// carries): a part noisier than its datasheet (device profiles). Random walks as given.
  double noise_factor = 1.0;
  /// Initial biases: drawn per axis with these sigmas unless given explicitly.
  double initial_gyro_bias_sigma = 2e-3;   ///< rad/s
  double initial_accel_bias_sigma = 3e-2;  ///< m/s^2
  std::optional<Eigen::Vector3d> initial_gyro_bias, initial_accel_bias;
};

class ImuModel {
 public:
  ImuModel(const ImuConfig& config, std::uint64_t seed);
  /// The reading at host time t_ns of the true state; `truth` receives the state with
  /// the biases of this sample. Call once per sample, in order.
  ImuSample measure(TimestampNs t_ns, const TrajectoryState& state, GroundTruthState& truth);
  const Eigen::Vector3d& gyro_bias() const { return b_g_; }
  const Eigen::Vector3d& accel_bias() const { return b_a_; }

 private:
  ImuConfig cfg_;
  Rng rng_;
  Eigen::Vector3d b_g_, b_a_;
};

/// The noise-free reading (no noise, no bias) of a state: what an ideal IMU measures.
ImuSample ideal_imu(TimestampNs t_ns, const TrajectoryState& state, double gravity_mps2);

}  // namespace geoposed::simulate
