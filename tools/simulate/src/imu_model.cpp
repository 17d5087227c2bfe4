#include "geoposed/simulate/imu_model.hpp"

#include <cmath>

namespace geoposed::simulate {

ImuSample ideal_imu(TimestampNs t_ns, const TrajectoryState& s, double gravity_mps2) {
  ImuSample m;
  m.t_ns = t_ns;
  m.w_B = s.w_B;
  m.a_B = s.q_WB.conjugate() * (s.a_WB + Eigen::Vector3d(0, 0, gravity_mps2));
  return m;
}

ImuModel::ImuModel(const ImuConfig& config, std::uint64_t seed) : cfg_(config), rng_(seed, "imu0") {
  auto draw = [&](double sigma) {
    return Eigen::Vector3d(rng_.normal(sigma), rng_.normal(sigma), rng_.normal(sigma));
  };
  b_g_ = cfg_.initial_gyro_bias ? *cfg_.initial_gyro_bias : draw(cfg_.initial_gyro_bias_sigma);
  b_a_ = cfg_.initial_accel_bias ? *cfg_.initial_accel_bias : draw(cfg_.initial_accel_bias_sigma);
}

ImuSample ImuModel::measure(TimestampNs t_ns, const TrajectoryState& s, GroundTruthState& truth) {
  const ImuNoiseModel& n = cfg_.noise;
  const double f = n.update_rate_hz;
  ImuSample m = ideal_imu(t_ns, s, cfg_.gravity_mps2);
  const double sg = cfg_.noise_factor * n.gyroscope_noise_density * std::sqrt(f);
  const double sa = cfg_.noise_factor * n.accelerometer_noise_density * std::sqrt(f);
  for (int i = 0; i < 3; ++i) m.w_B[i] += b_g_[i] + rng_.normal(sg);
  for (int i = 0; i < 3; ++i) m.a_B[i] += b_a_[i] + rng_.normal(sa);
  truth.t_ns = t_ns;
  truth.p_WB = s.p_WB;
  truth.q_WB = s.q_WB;
  truth.v_WB = s.v_WB;
  truth.b_g = b_g_;
  truth.b_a = b_a_;
  const double sbg = n.gyroscope_random_walk / std::sqrt(f);
  const double sba = n.accelerometer_random_walk / std::sqrt(f);
  for (int i = 0; i < 3; ++i) b_g_[i] += rng_.normal(sbg);
  for (int i = 0; i < 3; ++i) b_a_[i] += rng_.normal(sba);
  return m;
}

}  // namespace geoposed::simulate
