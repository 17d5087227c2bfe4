#include "geoposed/simulate/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "geoposed/simulate/rng.hpp"

namespace geoposed::simulate {
namespace {

double deg(double d) { return d * std::numbers::pi / 180.0; }

// Raised-cosine step from 0 (t <= a) to 1 (t >= b); C1.
double smooth_step(double t, double a, double b) {
  if (t <= a) return 0.0;
  if (t >= b) return 1.0;
  return 0.5 * (1.0 - std::cos(std::numbers::pi * (t - a) / (b - a)));
}

}  // namespace

CubicBSpline3::CubicBSpline3(double t_begin, double dt, std::vector<Eigen::Vector3d> control)
    : t_begin_(t_begin), dt_(dt), c_(std::move(control)) {
  if (c_.size() < 4 || !(dt_ > 0)) throw std::invalid_argument("B-spline needs 4 control points");
}

double CubicBSpline3::t_end() const {
  return c_.empty() ? t_begin_ : t_begin_ + static_cast<double>(c_.size() - 3) * dt_;
}

void CubicBSpline3::evaluate(double t, Eigen::Vector3d& x, Eigen::Vector3d& dx,
                             Eigen::Vector3d& ddx) const {
  const double s = std::clamp((t - t_begin_) / dt_, 0.0, static_cast<double>(c_.size() - 3));
  std::size_t i = static_cast<std::size_t>(std::floor(s));
  if (i > c_.size() - 4) i = c_.size() - 4;
  const double u = s - static_cast<double>(i);
  const double u2 = u * u, u3 = u2 * u, m = 1.0 - u;
  const double b[4] = {m * m * m / 6.0, (3 * u3 - 6 * u2 + 4) / 6.0,
                       (-3 * u3 + 3 * u2 + 3 * u + 1) / 6.0, u3 / 6.0};
  const double db[4] = {-m * m / 2.0, (3 * u2 - 4 * u) / 2.0, (-3 * u2 + 2 * u + 1) / 2.0,
                        u2 / 2.0};
  const double ddb[4] = {m, 3 * u - 2, -3 * u + 1, u};
  x.setZero();
  dx.setZero();
  ddx.setZero();
  for (int k = 0; k < 4; ++k) {
    x += b[k] * c_[i + k];
    dx += db[k] * c_[i + k];
    ddx += ddb[k] * c_[i + k];
  }
  dx /= dt_;
  ddx /= dt_ * dt_;
}

Trajectory::Trajectory(CubicBSpline3 position, CubicBSpline3 ypr, const Eigen::Matrix3d& R_PB)
    : position_(std::move(position)), ypr_(std::move(ypr)), R_PB_(R_PB) {}

TrajectoryState Trajectory::state(double t) const {
  TrajectoryState s;
  position_.evaluate(t, s.p_WB, s.v_WB, s.a_WB);
  Eigen::Vector3d e, de, dde;
  ypr_.evaluate(t, e, de, dde);
  const double yaw = e[0], pitch = e[1], roll = e[2];
  const Eigen::Quaterniond q_WP = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                                  Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                                  Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX());
  // ZYX Euler rates -> angular velocity in P.
  const double sr = std::sin(roll), cr = std::cos(roll), sp = std::sin(pitch), cp = std::cos(pitch);
  const Eigen::Vector3d w_P(de[2] - sp * de[0], cr * de[1] + sr * cp * de[0],
                            -sr * de[1] + cr * cp * de[0]);
  s.q_WB = (q_WP * Eigen::Quaterniond(R_PB_)).normalized();
  s.w_B = R_PB_.transpose() * w_P;
  return s;
}

Eigen::Matrix3d mount_rotation(const std::string& imu_mount) {
  Eigen::Matrix3d R;
  if (imu_mount == "vehicle") {
    R.setIdentity();
  } else if (imu_mount == "tablet") {
    // Columns: x_B = -y_P (right), y_B = z_P (up), z_B = -x_P (out of the screen).
    R << 0, 0, -1, -1, 0, 0, 0, 1, 0;
  } else {
    throw std::invalid_argument("unknown imu_mount '" + imu_mount +
                                "' (expected tablet or vehicle)");
  }
  return R;
}

namespace {

// The route as a smooth closed curve sampled every `ds` metres, with the speed limit
// that its curvature and the acceleration limits allow.
struct SmoothRoute {
  double ds = 0.25;
  std::vector<Eigen::Vector2d> p;
  std::vector<double> heading;  // unwrapped along one lap
  std::vector<double> v_limit;
  double length = 0.0;
  double lap_heading_change = 0.0;

  static double wrap_index(double s, double L) {
    double r = std::fmod(s, L);
    return r < 0 ? r + L : r;
  }
  // Linear interpolation at arc length s (any real; wraps).
  template <typename T>
  T at(const std::vector<T>& v, double s) const {
    const double r = wrap_index(s, length) / ds;
    const std::size_t n = v.size();
    const std::size_t i = static_cast<std::size_t>(r) % n;
    const double f = r - std::floor(r);
    return v[i] * (1.0 - f) + v[(i + 1) % n] * f;
  }
  double heading_at(double s) const {
    const double laps = std::floor(s / length);
    const double r = wrap_index(s, length) / ds;
    const std::size_t n = heading.size();
    const std::size_t i = static_cast<std::size_t>(r) % n;
    const double f = r - std::floor(r);
    const double h1 = (i + 1 == n) ? heading[0] + lap_heading_change : heading[i + 1];
    return laps * lap_heading_change + heading[i] * (1.0 - f) + h1 * f;
  }
};

SmoothRoute make_route(const TrajectoryConfig& c) {
  if (c.route.size() < 2) throw std::invalid_argument("trajectory.route needs at least 2 points");
  SmoothRoute r;
  // Densify the closed polyline.
  std::vector<Eigen::Vector2d> dense;
  const std::size_t n = c.route.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d a = c.route[i], b = c.route[(i + 1) % n];
    const int steps = std::max(1, static_cast<int>(std::ceil((b - a).norm() / r.ds)));
    for (int k = 0; k < steps; ++k) dense.push_back(a + (b - a) * (double(k) / steps));
  }
  // Gaussian smoothing, circular (rounds the corners).
  const double sigma = std::max(c.corner_radius_m, 0.3) / r.ds;
  const int half = static_cast<int>(std::ceil(3 * sigma));
  std::vector<double> w(2 * half + 1);
  double wsum = 0;
  for (int k = -half; k <= half; ++k)
    wsum += w[k + half] = std::exp(-0.5 * k * k / (sigma * sigma));
  const int m = static_cast<int>(dense.size());
  std::vector<Eigen::Vector2d> smooth(m, Eigen::Vector2d::Zero());
  for (int i = 0; i < m; ++i)
    for (int k = -half; k <= half; ++k)
      smooth[i] += w[k + half] / wsum * dense[((i + k) % m + m) % m];
  // Resample uniformly in arc length.
  std::vector<double> S(m + 1, 0.0);
  for (int i = 0; i < m; ++i) S[i + 1] = S[i] + (smooth[(i + 1) % m] - smooth[i]).norm();
  r.length = S[m];
  if (!(r.length > 1.0)) throw std::invalid_argument("trajectory.route is shorter than 1 m");
  const int count = static_cast<int>(std::floor(r.length / r.ds));
  r.ds = r.length / count;
  int j = 0;
  for (int k = 0; k < count; ++k) {
    const double s = k * r.ds;
    while (S[j + 1] < s) ++j;
    const double f = (s - S[j]) / std::max(S[j + 1] - S[j], 1e-12);
    r.p.push_back(smooth[j] * (1 - f) + smooth[(j + 1) % m] * f);
  }
  // Refine with Catmull-Rom through the samples (C1: the tangent has no kinks, which
  // linear interpolation between samples would turn into acceleration spikes).
  {
    const int M = static_cast<int>(r.p.size()), sub = 10;
    std::vector<Eigen::Vector2d> fine;
    fine.reserve(static_cast<std::size_t>(M) * sub);
    for (int i = 0; i < M; ++i) {
      const Eigen::Vector2d &P0 = r.p[(i + M - 1) % M], &P1 = r.p[i], &P2 = r.p[(i + 1) % M],
                            &P3 = r.p[(i + 2) % M];
      for (int k = 0; k < sub; ++k) {
        const double u = double(k) / sub;
        fine.push_back(0.5 *
                       (2.0 * P1 + (P2 - P0) * u + (2.0 * P0 - 5.0 * P1 + 4.0 * P2 - P3) * u * u +
                        (3.0 * P1 - P0 - 3.0 * P2 + P3) * u * u * u));
      }
    }
    double len = 0;
    for (std::size_t i = 0; i < fine.size(); ++i)
      len += (fine[(i + 1) % fine.size()] - fine[i]).norm();
    r.p = std::move(fine);
    r.length = len;
    r.ds = len / static_cast<double>(r.p.size());
  }
  // Heading (unwrapped) and curvature.
  const int N = static_cast<int>(r.p.size());
  r.heading.resize(N);
  double prev = 0;
  for (int i = 0; i < N; ++i) {
    const Eigen::Vector2d d = r.p[(i + 1) % N] - r.p[(i + N - 1) % N];
    double h = std::atan2(d.y(), d.x());
    if (i > 0) h = prev + std::remainder(h - prev, 2 * std::numbers::pi);
    r.heading[i] = prev = h;
  }
  r.lap_heading_change =
      std::round((r.heading[N - 1] + std::remainder(r.heading[0] - r.heading[N - 1], 2 * std::numbers::pi) -
                  r.heading[0]) /
                 (2 * std::numbers::pi)) *
      2 * std::numbers::pi;
  r.v_limit.assign(N, c.speed_mps);
  for (int i = 0; i < N; ++i) {
    const double h1 = r.heading[(i + 1) % N] + ((i + 1 == N) ? r.lap_heading_change : 0.0);
    const double h0 = i == 0 ? r.heading[N - 1] - r.lap_heading_change : r.heading[i - 1];
    const double kappa = std::abs(h1 - h0) / (2 * r.ds);
    if (kappa > 1e-9) r.v_limit[i] = std::min(c.speed_mps, std::sqrt(c.max_lateral_accel / kappa));
  }
  // Forward and backward passes (twice round the loop) for the longitudinal limit.
  const double a = std::max(c.max_longitudinal_accel, 0.05);
  for (int pass = 0; pass < 2; ++pass) {
    for (int k = 1; k <= 2 * N; ++k) {
      const int i = k % N, p = (k - 1) % N;
      r.v_limit[i] = std::min(r.v_limit[i], std::sqrt(r.v_limit[p] * r.v_limit[p] + 2 * a * r.ds));
    }
    for (int k = 2 * N - 1; k >= 0; --k) {
      const int i = k % N, nx = (k + 1) % N;
      r.v_limit[i] =
          std::min(r.v_limit[i], std::sqrt(r.v_limit[nx] * r.v_limit[nx] + 2 * a * r.ds));
    }
  }
  return r;
}

}  // namespace

Trajectory build_trajectory(const TrajectoryConfig& c, double t_begin, double t_end,
                            std::uint64_t seed) {
  const SmoothRoute route = make_route(c);
  const Eigen::Matrix3d R_PB = mount_rotation(c.imu_mount);
  const double dt = 0.02;  // control point spacing [s]
  const int n = static_cast<int>(std::ceil((t_end - t_begin) / dt)) + 4;

  // Speed factor of stops (and of the still start), 0 = standing.
  auto stop_bump = [&](const Stop& st, double t) {
    return smooth_step(t, st.t_s - c.ramp_s, st.t_s) *
           (1.0 - smooth_step(t, st.t_s + st.duration_s, st.t_s + st.duration_s + c.ramp_s));
  };
  auto speed_factor = [&](double t) {
    double f = smooth_step(t, c.start_still_s, c.start_still_s + c.ramp_s);
    for (const Stop& st : c.stops) f *= 1.0 - stop_bump(st, t);
    return f;
  };

  // Tremor: three sinusoids per axis, frequencies and phases from the seed.
  Rng rng(seed, "trajectory.tremor");
  double tremor_f[3][3], tremor_ph[3][3];
  for (auto& axis : tremor_f)
    for (double& f : axis) f = rng.uniform(0.15, 2.0);
  for (auto& axis : tremor_ph)
    for (double& p : axis) p = rng.uniform(0, 2 * std::numbers::pi);
  auto tremor = [&](int axis, double t) {
    double x = 0;
    for (int k = 0; k < 3; ++k) x += std::sin(2 * std::numbers::pi * tremor_f[axis][k] * t + tremor_ph[axis][k]);
    return deg(c.tremor_deg) * x / std::sqrt(3.0);
  };

  std::vector<Eigen::Vector3d> pos(n), ypr(n);
  const double t0 = t_begin - dt;  // time of control point 0
  const double h = 0.002;          // integration step of the arc length
  double s = c.start_arclength_m, phase = 0.0, t = t0;
  for (int k = 0; k < n; ++k) {
    const double tk = t0 + k * dt;
    while (t < tk - 1e-12) {  // integrate s and the gait phase up to tk (midpoint rule)
      const double step = std::min(h, tk - t);
      const double tm = t + 0.5 * step;
      const double v = route.at(route.v_limit, s) * speed_factor(tm);
      s += v * step;
      phase += 2 * std::numbers::pi * c.step_hz * step * v / std::max(c.speed_mps, 1e-6);
      t += step;
    }
    const double a = route.at(route.v_limit, s) * speed_factor(tk) / std::max(c.speed_mps, 1e-6);
    const Eigen::Vector2d xy = route.at(route.p, s);
    const double heading = route.heading_at(s);
    const Eigen::Vector2d left(-std::sin(heading), std::cos(heading));
    const Eigen::Vector2d lateral = left * (c.sway_m * a * std::sin(0.5 * phase));
    pos[k] = Eigen::Vector3d(xy.x() + lateral.x(), xy.y() + lateral.y(),
                             c.height_m + c.bob_m * a * std::sin(phase));
    double yaw = heading + deg(c.yaw_offset_deg) + tremor(0, tk);
    for (const Pan& p : c.pans) yaw += deg(p.amplitude_deg) * std::sin(2 * std::numbers::pi * tk / p.period_s);
    for (const Stop& st : c.stops)
      yaw += deg(st.pan_deg) * stop_bump(st, tk) *
             std::sin(2 * std::numbers::pi * (tk - st.t_s + c.ramp_s) / (st.duration_s + 2 * c.ramp_s));
    const double pitch =
        -deg(c.tilt_up_deg) + deg(c.gait_pitch_deg) * a * std::sin(phase + 0.7) + tremor(1, tk);
    const double roll = deg(c.gait_roll_deg) * a * std::sin(0.5 * phase + 0.3) + tremor(2, tk);
    ypr[k] = Eigen::Vector3d(yaw, pitch, roll);
  }
  return Trajectory(CubicBSpline3(t0 + dt, dt, std::move(pos)),
                    CubicBSpline3(t0 + dt, dt, std::move(ypr)), R_PB);
}

}  // namespace geoposed::simulate
