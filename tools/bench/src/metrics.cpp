#include "geoposed/bench/metrics.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "geoposed/fusion/chi_square.hpp"

namespace geoposed::bench {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double wrap_pi(double a) {
  a = std::remainder(a, 2.0 * std::numbers::pi);  // [-pi, pi]
  return a <= -std::numbers::pi ? a + 2.0 * std::numbers::pi : a;
}

}  // namespace

ErrorStats error_stats(std::vector<double> values) {
  ErrorStats s;
  s.count = values.size();
  if (values.empty()) {
    s.rmse = s.mean = s.median = s.max = kNaN;
    return s;
  }
  double sum = 0, sum_sq = 0, mx = 0;
  for (double v : values) {
    sum += v;
    sum_sq += v * v;
    mx = std::max(mx, v);
  }
  const double n = static_cast<double>(values.size());
  s.mean = sum / n;
  s.rmse = std::sqrt(sum_sq / n);
  s.max = mx;
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid), values.end());
  if (values.size() % 2 == 1) {
    s.median = values[mid];
  } else {
    const double upper = values[mid];
    const double lower =
        *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid));
    s.median = 0.5 * (lower + upper);
  }
  return s;
}

RotationError rotation_error(const Eigen::Quaterniond& q_W_true,
                             const Eigen::Quaterniond& q_W_est) {
  Eigen::Quaterniond d = (q_W_true * q_W_est.conjugate()).normalized();
  if (d.w() < 0) d.coeffs() = -d.coeffs();
  RotationError r;
  r.angle_rad = 2.0 * std::atan2(d.vec().norm(), d.w());
  r.tilt_rad = 2.0 * std::atan2(std::hypot(d.x(), d.y()), std::hypot(d.w(), d.z()));
  r.yaw_rad = wrap_pi(2.0 * std::atan2(d.z(), d.w()));
  return r;
}

Eigen::Vector3d euler_zyx(const Eigen::Quaterniond& q_WB) {
  const Eigen::Matrix3d R = q_WB.normalized().toRotationMatrix();
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return {roll, pitch, yaw};
}

AteResult compute_ate(const std::vector<AssociatedPair>& pairs, const Alignment& alignment,
                      bool oriented, const Pose& T_X_B) {
  std::vector<double> pos, hor, ver, ang, tilt, yaw, roll, pitch;
  for (const AssociatedPair& p : pairs) {
    const Eigen::Vector3d e = p.T_W_X_true.p - alignment.apply(p.T_W_X_est.p);
    pos.push_back(e.norm());
    hor.push_back(e.head<2>().norm());
    ver.push_back(std::abs(e.z()));
    if (!oriented) continue;
    const Eigen::Quaterniond q_est = alignment.apply(p.T_W_X_est.q);
    const RotationError r = rotation_error(p.T_W_X_true.q, q_est);
    ang.push_back(r.angle_rad * kRadToDeg);
    tilt.push_back(r.tilt_rad * kRadToDeg);
    yaw.push_back(std::abs(r.yaw_rad) * kRadToDeg);
    const Eigen::Vector3d eu_true = euler_zyx(p.T_W_X_true.q * T_X_B.q);
    const Eigen::Vector3d eu_est = euler_zyx(q_est * T_X_B.q);
    roll.push_back(std::abs(wrap_pi(eu_true.x() - eu_est.x())) * kRadToDeg);
    pitch.push_back(std::abs(eu_true.y() - eu_est.y()) * kRadToDeg);
  }
  AteResult out;
  out.position = error_stats(std::move(pos));
  out.horizontal = error_stats(std::move(hor));
  out.vertical = error_stats(std::move(ver));
  out.oriented = oriented;
  out.rotation = error_stats(std::move(ang));
  out.tilt = error_stats(std::move(tilt));
  out.yaw = error_stats(std::move(yaw));
  out.roll = error_stats(std::move(roll));
  out.pitch = error_stats(std::move(pitch));
  return out;
}

std::vector<RpeWindow> compute_rpe(const std::vector<AssociatedPair>& pairs,
                                   const Alignment& alignment, bool oriented,
                                   const std::vector<double>& distances_m) {
  const std::size_t n = pairs.size();
  std::vector<double> dist(n, 0.0);
  for (std::size_t k = 1; k < n; ++k)
    dist[k] = dist[k - 1] + (pairs[k].T_W_X_true.p - pairs[k - 1].T_W_X_true.p).norm();
  std::vector<Pose> est(n);
  for (std::size_t k = 0; k < n; ++k)
    est[k] = Pose{alignment.apply(pairs[k].T_W_X_est.q), alignment.apply(pairs[k].T_W_X_est.p)};

  std::vector<RpeWindow> out;
  for (double d : distances_m) {
    std::vector<double> trans, rot;
    std::size_t j = 0;
    for (std::size_t i = 0; i < n; ++i) {
      j = std::max(j, i);
      while (j < n && dist[j] - dist[i] < d) ++j;
      if (j >= n) break;
      const Pose& Ti = pairs[i].T_W_X_true;
      const Pose& Tj = pairs[j].T_W_X_true;
      if (oriented) {
        const Pose E = (Ti.inverse() * Tj).inverse() * (est[i].inverse() * est[j]);
        trans.push_back(E.p.norm());
        rot.push_back(Eigen::AngleAxisd(E.q).angle() * kRadToDeg);
      } else {
        trans.push_back(((est[j].p - est[i].p) - (Tj.p - Ti.p)).norm());
      }
    }
    RpeWindow w;
    w.distance_m = d;
    std::vector<double> pct, rot100;
    for (double t : trans) pct.push_back(100.0 * t / d);
    for (double r : rot) rot100.push_back(100.0 * r / d);
    w.translation_m = error_stats(std::move(trans));
    w.translation_pct = error_stats(std::move(pct));
    w.rotation_deg = error_stats(std::move(rot));
    w.rotation_deg_per_100m = error_stats(std::move(rot100));
    out.push_back(w);
  }
  return out;
}

std::optional<double> nees(const Eigen::VectorXd& e, const Eigen::MatrixXd& P) {
  if (P.rows() != e.size() || P.cols() != e.size()) return std::nullopt;
  if (!P.allFinite() || !e.allFinite()) return std::nullopt;
  const Eigen::LLT<Eigen::MatrixXd> llt(P);
  if (llt.info() != Eigen::Success) return std::nullopt;
  // e^T P^-1 e = |L^-1 e|^2.
  const Eigen::VectorXd w = llt.matrixL().solve(e);
  const double v = w.squaredNorm();
  if (!std::isfinite(v)) return std::nullopt;
  return v;
}

Eigen::Matrix<double, 6, 1> pose_error(const Pose& T_true, const Pose& T_est) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = T_true.p - T_est.p;
  Eigen::Quaterniond d = (T_est.q.conjugate() * T_true.q).normalized();
  const Eigen::AngleAxisd aa(d);
  e.tail<3>() = aa.angle() * aa.axis();
  return e;
}

NeesStats nees_stats(const std::vector<double>& values, std::size_t dof) {
  NeesStats s;
  s.dof = dof;
  s.count = values.size();
  if (values.empty() || dof == 0) {
    s.mean = s.median = s.fraction_in_band = s.coverage95 = kNaN;
    return s;
  }
  const int d = static_cast<int>(dof);
  const double lo = fusion::chi_square_quantile(0.025, d),
               hi = fusion::chi_square_quantile(0.975, d);
  const double c95 = fusion::chi_square_quantile(0.95, d);
  std::size_t in_band = 0, covered = 0;
  double sum = 0;
  for (double v : values) {
    sum += v;
    if (v >= lo && v <= hi) ++in_band;
    if (v < c95) ++covered;
  }
  const double n = static_cast<double>(values.size());
  s.mean = sum / n;
  s.median = error_stats(values).median;
  s.fraction_in_band = static_cast<double>(in_band) / n;
  s.coverage95 = static_cast<double>(covered) / n;
  return s;
}

}  // namespace geoposed::bench
