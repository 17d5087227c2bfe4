#pragma once
// Deterministic synthetic scenarios for the fusion tests: an analytic trajectory with
// its exact IMU readings, plus seeded sensor noise, bias random walks, GNSS and
// magnetometer measurements. Independent of the simulator (tools/simulate).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <random>
#include <vector>

#include "geoposed/core/samples.hpp"
#include "geoposed/fusion/ekf_update.hpp"
#include "geoposed/fusion/estimator.hpp"
#include "geoposed/fusion/gnss_measurement.hpp"
#include "geoposed/fusion/imu_propagator.hpp"
#include "geoposed/fusion/state.hpp"

namespace geoposed::fusion::testing {

/// Smooth analytic motion: a horizontal circle with a vertical sine, yaw following the
/// circle, small roll/pitch oscillations. Every quantity is closed-form.
struct Trajectory {
  double radius_m = 20.0;
  double omega = 0.1;  ///< angular rate around the circle [rad/s]
  double z_amp_m = 1.0, z_omega = 0.3;
  double roll_amp = 0.08, roll_omega = 0.7;
  double pitch_amp = 0.06, pitch_omega = 0.5;
  double yaw0 = 0.3;
  bool stationary = false;  ///< true: fixed pose (p0, roll/pitch/yaw at t = 0)

  Eigen::Vector3d position(double t) const;
  Eigen::Vector3d velocity(double t) const;
  Eigen::Vector3d acceleration(double t) const;
  Eigen::Quaterniond orientation(double t) const;
  Eigen::Vector3d angular_rate_B(double t) const;
  /// Exact specific force in B for gravity magnitude g.
  Eigen::Vector3d specific_force_B(double t, double g) const;
};

struct SensorSetup {
  double imu_rate_hz = 200.0;
  ImuNoiseDensities noise;
  bool imu_noise = true;
  double gravity = kStandardGravity;
  double gnss_rate_hz = 5.0;
  double gnss_sigma_h = 1.0, gnss_sigma_v = 2.0;
  double gnss_vel_sigma = 0.1;
  bool gnss_climb = true;  ///< false: horizontal velocity only (NMEA RMC/VTG have no climb)
  /// A first-order Gauss-Markov vertical error added to the fixes (stationary sigma,
  /// correlation time; 0: none), from its own random stream; gnss_sigma_v stays the
  /// reported (total) sigma, the white part is sqrt(sigma_v^2 - gm^2).
  double gnss_gm_v_m = 0.0, gnss_gm_tau_s = 100.0;
  Eigen::Vector3d p_BA = Eigen::Vector3d(0.1, 0.2, 0.3);
  double mag_rate_hz = 20.0;
  double mag_sigma_uT = 0.5;
  double declination_rad = 0.08;
  double field_h_uT = 21.0, field_down_uT = 43.0;
  Eigen::Vector3d b_g0 = Eigen::Vector3d::Zero(), b_a0 = Eigen::Vector3d::Zero();
  bool bias_walk = true;
};

struct Scenario {
  std::vector<ImuSample> imu;
  std::vector<NominalState> truth;  ///< at each IMU sample (biases included)
  std::vector<GnssMeasurement> gnss;
  std::vector<double> gnss_gm_v;  ///< the Gauss-Markov vertical error of each fix
  std::vector<MagSample> mag;
};

/// Samples the trajectory for `duration_s` from t0_ns with the given sensors and seed.
Scenario make_scenario(const Trajectory& traj, const SensorSetup& sensors, double duration_s,
                       std::uint64_t seed, TimestampNs t0_ns = 1'000'000'000);

/// The earth field in W for the setup (declination east, pointing down).
Eigen::Vector3d field_W(const SensorSetup& s);

/// Expects H == -d r(x (+) d) / d d at d = 0 (central differences), column by column.
template <int M, typename ResidualFn>
Eigen::Matrix<double, M, kErrorDim> numerical_jacobian(const NominalState& x, ResidualFn r,
                                                       double eps = 1e-6) {
  Eigen::Matrix<double, M, kErrorDim> H;
  for (int i = 0; i < kErrorDim; ++i) {
    ErrorVector d = ErrorVector::Zero();
    d(i) = eps;
    NominalState xp = x, xm = x;
    inject_error(xp, d);
    inject_error(xm, -d);
    H.col(i) = -(r(xp) - r(xm)) / (2.0 * eps);
  }
  return H;
}

/// A state with everything non-trivial (rotated, moving, biased) for Jacobian tests.
NominalState generic_state();

}  // namespace geoposed::fusion::testing

namespace geoposed::fusion::testing {

/// An estimator configuration matching the sensor setup (noise densities, lever arm,
/// declination, magnetometer noise).
EstimatorConfig config_for(const SensorSetup& s);

/// The prior used by the scenario tests.
ErrorCovariance initial_covariance(const Eigen::Quaterniond& q_WB);

/// A walk round a circle (8 m radius, 0.2 rad/s) with the device held at a yaw of 2.5 rad,
/// unrelated to the direction of travel, GNSS at 1 Hz and the magnetometer disabled in the
/// configuration: the yaw has to come from IMU + GNSS velocity (the yaw GSF).
struct MagnetometerFreeCircle {
  Scenario scenario;
  EstimatorConfig config;
};
MagnetometerFreeCircle magnetometer_free_circle(double duration_s, std::uint64_t seed);

/// An initial estimate: truth (+) a draw from `P0` (so the error is N(0, P0)).
FilterState perturbed_start(const NominalState& truth, const ErrorCovariance& P0,
                            std::uint64_t seed);

/// Feeds a scenario to an initialised estimator: magnetometer samples in time, GNSS
/// fixes `gnss_delay_ns(i)` after their time (those still in flight after the last IMU
/// sample at the end), IMU samples in order. `on_imu(k)` runs
/// after IMU sample k was added.
template <typename Delay, typename OnImu>
void feed(Estimator& est, const Scenario& sc, Delay gnss_delay_ns, OnImu on_imu,
          bool use_mag = true) {
  std::vector<std::pair<TimestampNs, std::size_t>> arrivals;
  for (std::size_t i = 0; i < sc.gnss.size(); ++i)
    arrivals.emplace_back(sc.gnss[i].t_ns + gnss_delay_ns(i), i);
  std::stable_sort(arrivals.begin(), arrivals.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::size_t gi = 0, mi = 0;
  for (std::size_t k = 1; k < sc.imu.size(); ++k) {
    const TimestampNs t = sc.imu[k].t_ns;
    while (use_mag && mi < sc.mag.size() && sc.mag[mi].t_ns <= t) est.add_mag(sc.mag[mi++]);
    while (gi < arrivals.size() && arrivals[gi].first <= t)
      est.add_gnss(sc.gnss[arrivals[gi++].second]);
    est.add_imu(sc.imu[k]);
    on_imu(k);
  }
  // Fixes still in flight at the end arrive late.
  while (gi < arrivals.size()) est.add_gnss(sc.gnss[arrivals[gi++].second]);
}

}  // namespace geoposed::fusion::testing
