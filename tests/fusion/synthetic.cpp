#include "synthetic.hpp"

#include <cmath>

namespace geoposed::fusion::testing {

Eigen::Vector3d Trajectory::position(double t) const {
  if (stationary) t = 0.0;
  const double a = omega * t;
  return {radius_m * std::cos(a), radius_m * std::sin(a), z_amp_m * std::sin(z_omega * t)};
}

Eigen::Vector3d Trajectory::velocity(double t) const {
  if (stationary) return Eigen::Vector3d::Zero();
  const double a = omega * t;
  return {-radius_m * omega * std::sin(a), radius_m * omega * std::cos(a),
          z_amp_m * z_omega * std::cos(z_omega * t)};
}

Eigen::Vector3d Trajectory::acceleration(double t) const {
  if (stationary) return Eigen::Vector3d::Zero();
  const double a = omega * t;
  return {-radius_m * omega * omega * std::cos(a), -radius_m * omega * omega * std::sin(a),
          -z_amp_m * z_omega * z_omega * std::sin(z_omega * t)};
}

namespace {
struct Euler {
  double roll, pitch, yaw, droll, dpitch, dyaw;
};
Euler euler(const Trajectory& tr, double t) {
  if (tr.stationary) return {tr.roll_amp, tr.pitch_amp, tr.yaw0, 0, 0, 0};
  return {tr.roll_amp * std::sin(tr.roll_omega * t),
          tr.pitch_amp * std::sin(tr.pitch_omega * t),
          tr.yaw0 + tr.omega * t,
          tr.roll_amp * tr.roll_omega * std::cos(tr.roll_omega * t),
          tr.pitch_amp * tr.pitch_omega * std::cos(tr.pitch_omega * t),
          tr.omega};
}
}  // namespace

Eigen::Quaterniond Trajectory::orientation(double t) const {
  const Euler e = euler(*this, t);
  return (Eigen::AngleAxisd(e.yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(e.pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(e.roll, Eigen::Vector3d::UnitX()))
      .normalized();
}

Eigen::Vector3d Trajectory::angular_rate_B(double t) const {
  // R = Rz(yaw) Ry(pitch) Rx(roll): w_B = [dr - dy sp, dp cr + dy cp sr, -dp sr + dy cp cr].
  const Euler e = euler(*this, t);
  const double sr = std::sin(e.roll), cr = std::cos(e.roll);
  const double sp = std::sin(e.pitch), cp = std::cos(e.pitch);
  return {e.droll - e.dyaw * sp, e.dpitch * cr + e.dyaw * cp * sr,
          -e.dpitch * sr + e.dyaw * cp * cr};
}

Eigen::Vector3d Trajectory::specific_force_B(double t, double g) const {
  return orientation(t).conjugate() * (acceleration(t) - Eigen::Vector3d(0, 0, -g));
}

Eigen::Vector3d field_W(const SensorSetup& s) {
  return {s.field_h_uT * std::sin(s.declination_rad), s.field_h_uT * std::cos(s.declination_rad),
          -s.field_down_uT};
}

Scenario make_scenario(const Trajectory& traj, const SensorSetup& s, double duration_s,
                       std::uint64_t seed, TimestampNs t0_ns) {
  Scenario sc;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  const auto randn3 = [&]() { return Eigen::Vector3d(n01(rng), n01(rng), n01(rng)); };
  const DurationNs dt_ns = from_seconds(1.0 / s.imu_rate_hz);
  const double dt = to_seconds(dt_ns);
  const std::size_t n = static_cast<std::size_t>(duration_s * s.imu_rate_hz) + 1;
  Eigen::Vector3d b_g = s.b_g0, b_a = s.b_a0;
  const double sg = s.imu_noise ? s.noise.gyro_noise / std::sqrt(dt) : 0.0;
  const double sa = s.imu_noise ? s.noise.accel_noise / std::sqrt(dt) : 0.0;
  const double sbg = s.bias_walk ? s.noise.gyro_random_walk * std::sqrt(dt) : 0.0;
  const double sba = s.bias_walk ? s.noise.accel_random_walk * std::sqrt(dt) : 0.0;
  sc.imu.reserve(n);
  sc.truth.reserve(n);
  for (std::size_t k = 0; k < n; ++k) {
    const TimestampNs t_ns = t0_ns + static_cast<TimestampNs>(k) * dt_ns;
    const double t = to_seconds(t_ns - t0_ns);
    NominalState x;
    x.t_ns = t_ns;
    x.p_WB = traj.position(t);
    x.v_WB = traj.velocity(t);
    x.q_WB = traj.orientation(t);
    x.b_g = b_g;
    x.b_a = b_a;
    sc.truth.push_back(x);
    ImuSample imu;
    imu.t_ns = t_ns;
    imu.w_B = traj.angular_rate_B(t) + b_g + sg * randn3();
    imu.a_B = traj.specific_force_B(t, s.gravity) + b_a + sa * randn3();
    sc.imu.push_back(imu);
    b_g += sbg * randn3();
    b_a += sba * randn3();
  }
  // GNSS and magnetometer at exact multiples of their periods (on IMU sample times or
  // between them), from the truth at those times.
  const auto truth_at = [&](double t) {
    NominalState x;
    x.p_WB = traj.position(t);
    x.v_WB = traj.velocity(t);
    x.q_WB = traj.orientation(t);
    return x;
  };
  if (s.gnss_rate_hz > 0) {
    const DurationNs period = from_seconds(1.0 / s.gnss_rate_hz);
    std::mt19937_64 gm_rng(seed ^ 0x9e3779b97f4a7c15ULL);  // own stream: others keep their draws
    const double gm_phi = s.gnss_gm_v_m > 0 ? std::exp(-to_seconds(period) / s.gnss_gm_tau_s) : 0;
    double gm = s.gnss_gm_v_m > 0 ? s.gnss_gm_v_m * n01(gm_rng) : 0.0;
    const double white_v =
        std::sqrt(std::max(s.gnss_sigma_v * s.gnss_sigma_v - s.gnss_gm_v_m * s.gnss_gm_v_m, 0.0));
    for (TimestampNs t_ns = t0_ns + period; t_ns <= sc.imu.back().t_ns; t_ns += period) {
      const double t = to_seconds(t_ns - t0_ns);
      const NominalState x = truth_at(t);
      GnssMeasurement m;
      m.t_ns = t_ns;
      m.quality = GnssQuality::kGps;
      m.position.t_ns = t_ns;
      m.position.cov_W =
          Eigen::Vector3d(s.gnss_sigma_h * s.gnss_sigma_h, s.gnss_sigma_h * s.gnss_sigma_h,
                          s.gnss_sigma_v * s.gnss_sigma_v)
              .asDiagonal();
      Eigen::Vector3d noise(s.gnss_sigma_h * n01(rng), s.gnss_sigma_h * n01(rng),
                            s.gnss_sigma_v * n01(rng));
      if (s.gnss_gm_v_m > 0) {
        noise.z() = noise.z() / s.gnss_sigma_v * white_v + gm;
        sc.gnss_gm_v.push_back(gm);
        gm = gm_phi * gm + s.gnss_gm_v_m * std::sqrt(1.0 - gm_phi * gm_phi) * n01(gm_rng);
      }
      m.position.p_WA = x.p_WB + x.q_WB * s.p_BA + noise;
      if (s.gnss_vel_sigma > 0) {
        GnssVelocityMeasurement v;
        v.t_ns = t_ns;
        v.horizontal_only = !s.gnss_climb;
        v.cov_W = Eigen::Matrix3d::Identity() * s.gnss_vel_sigma * s.gnss_vel_sigma;
        v.v_WA =
            x.v_WB + x.q_WB * traj.angular_rate_B(t).cross(s.p_BA) + s.gnss_vel_sigma * randn3();
        m.velocity = v;
      }
      sc.gnss.push_back(m);
    }
  }
  if (s.mag_rate_hz > 0) {
    const DurationNs period = from_seconds(1.0 / s.mag_rate_hz);
    const Eigen::Vector3d mW = field_W(s);
    for (TimestampNs t_ns = t0_ns + period / 2; t_ns <= sc.imu.back().t_ns; t_ns += period) {
      const double t = to_seconds(t_ns - t0_ns);
      MagSample m;
      m.t_ns = t_ns;
      m.m_B = traj.orientation(t).conjugate() * mW + s.mag_sigma_uT * randn3();
      sc.mag.push_back(m);
    }
  }
  return sc;
}

NominalState generic_state() {
  NominalState x;
  x.t_ns = 5'000'000'000;
  x.p_WB = Eigen::Vector3d(10.0, -4.0, 2.0);
  x.v_WB = Eigen::Vector3d(1.5, -0.7, 0.2);
  x.q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.3, -0.5, 0.8).normalized()));
  x.b_g = Eigen::Vector3d(0.01, -0.02, 0.005);
  x.b_a = Eigen::Vector3d(0.1, 0.05, -0.08);
  return x;
}

}  // namespace geoposed::fusion::testing

namespace geoposed::fusion::testing {

EstimatorConfig config_for(const SensorSetup& s) {
  EstimatorConfig c;
  c.imu_noise = s.noise;
  c.imu_rate_hz = s.imu_rate_hz;
  c.p_BA = s.p_BA;
  c.declination_rad = s.declination_rad;
  c.gravity_mps2 = s.gravity;
  c.mag.noise.sigma_field_uT = s.mag_sigma_uT;
  c.mag.noise.sigma_heading_rad = 0.0;  // the synthetic field has no disturbances
  c.mag.max_rate_hz = s.mag_rate_hz;
  c.mag.calibrate = false;  // the synthetic magnetometer is calibrated (no hard iron)
  // ... and so is the synthetic IMU (its biases start at b_g0, b_a0, zero unless a test
  // sets them): it declares the spread the simulator's default sensor declares
  // (session.yaml imu0.gyroscope_bias_sigma / accelerometer_bias_sigma), not a raw
  // part's, which is the filter's default (initializer.hpp, InitialSigmas).
  c.init.sigmas.gyro_bias = 0.005;
  c.init.sigmas.accel_bias = 0.05;
  c.gnss.error_correlation_s = 0.0;  // the synthetic GNSS errors are white
  c.gnss.sigma_scale = 1.0;          // and exactly as reported
  // White unless the setup adds a Gauss-Markov vertical error: then the filter models it.
  c.gnss.vertical_bias_fraction = s.gnss_gm_v_m > 0 ? s.gnss_gm_v_m / s.gnss_sigma_v : 0.0;
  c.gnss.vertical_bias_tau_s = s.gnss_gm_tau_s;
  return c;
}

ErrorCovariance initial_covariance(const Eigen::Quaterniond& q_WB) {
  ErrorCovariance P = ErrorCovariance::Zero();
  P.block<3, 3>(ErrorIndex::kP, ErrorIndex::kP) = Eigen::Vector3d(1.0, 1.0, 4.0).asDiagonal();
  P.block<3, 3>(ErrorIndex::kV, ErrorIndex::kV) = Eigen::Matrix3d::Identity() * 0.01;
  P.block<3, 3>(ErrorIndex::kTheta, ErrorIndex::kTheta) = body_orientation_covariance(
      q_WB, Eigen::Vector3d(0.01 * 0.01, 0.01 * 0.01, 0.05 * 0.05).asDiagonal());
  P.block<3, 3>(ErrorIndex::kBg, ErrorIndex::kBg) = Eigen::Matrix3d::Identity() * 1e-3 * 1e-3;
  P.block<3, 3>(ErrorIndex::kBa, ErrorIndex::kBa) = Eigen::Matrix3d::Identity() * 0.02 * 0.02;
  return P;
}

FilterState perturbed_start(const NominalState& truth, const ErrorCovariance& P0,
                            std::uint64_t seed) {
  std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ULL);
  std::normal_distribution<double> n01(0.0, 1.0);
  // The IMU core's error only (P0 has no receiver-error variance before the first fix).
  Eigen::Matrix<double, kCoreDim, 1> w;
  for (int i = 0; i < kCoreDim; ++i) w(i) = n01(rng);
  const Eigen::LLT<Eigen::Matrix<double, kCoreDim, kCoreDim>> llt(
      P0.topLeftCorner<kCoreDim, kCoreDim>());
  FilterState st;
  st.x = truth;
  ErrorVector dx = ErrorVector::Zero();
  dx.head<kCoreDim>() = llt.matrixL() * w;
  inject_error(st.x, dx);
  st.P = P0;
  return st;
}

MagnetometerFreeCircle magnetometer_free_circle(double duration_s, std::uint64_t seed) {
  Trajectory traj;
  traj.yaw0 = 2.5;
  traj.radius_m = 8.0;
  traj.omega = 0.2;
  SensorSetup s;
  s.gnss_rate_hz = 1.0;
  MagnetometerFreeCircle out{make_scenario(traj, s, duration_s, seed), config_for(s)};
  out.config.mag.enabled = false;
  return out;
}

}  // namespace geoposed::fusion::testing
