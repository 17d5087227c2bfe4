#include "geoposed/simulate/mag_model.hpp"

#include <cmath>
#include <numbers>

namespace geoposed::simulate {

Eigen::Vector3d earth_field_W(const MagConfig& c) {
  const double d = c.declination_deg * std::numbers::pi / 180.0;
  const double i = c.inclination_deg * std::numbers::pi / 180.0;
  const double h = c.intensity_uT * std::cos(i);
  return {h * std::sin(d), h * std::cos(d), -c.intensity_uT * std::sin(i)};
}

MagModel::MagModel(const MagConfig& config, const Scene& scene, std::uint64_t seed)
    : cfg_(config), scene_(scene), rng_(seed, "mag0"), m_W_(earth_field_W(config)) {}

Eigen::Vector3d MagModel::disturbance_W(const Eigen::Vector3d& p) const {
  Eigen::Vector3d d = Eigen::Vector3d::Zero();
  if (!cfg_.disturbances) return d;
  for (const Plane& q : scene_.planes) {
    if (q.mag_disturbance_W.isZero()) continue;
    const double dist = (q.closest_point(p) - p).norm();
    if (dist < 8 * q.mag_decay_m) d += q.mag_disturbance_W * std::exp(-dist / q.mag_decay_m);
  }
  return d;
}

Eigen::Vector3d MagModel::transient_W(double t) const {
  Eigen::Vector3d d = Eigen::Vector3d::Zero();
  for (const MagTransient& tr : cfg_.transients) {
    if (!(tr.duration_s > 0) || t < tr.t_s || t > tr.t_s + tr.duration_s) continue;
    const double x = (t - tr.t_s) / tr.duration_s;  // 0..1
    d += tr.field_W * 0.5 * (1.0 - std::cos(2.0 * std::numbers::pi * x));
  }
  return d;
}

MagSample MagModel::measure(TimestampNs t_ns, const TrajectoryState& s, double t_s) {
  MagSample m;
  m.t_ns = t_ns;
  const Eigen::Vector3d field_B =
      s.q_WB.conjugate() * (m_W_ + disturbance_W(s.p_WB) + transient_W(t_s));
  m.m_B = cfg_.soft_iron * field_B + cfg_.hard_iron_uT;
  for (int i = 0; i < 3; ++i) m.m_B[i] += rng_.normal(cfg_.noise_uT);
  return m;
}

}  // namespace geoposed::simulate
