#include "geoposed/bench/pairs.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>

#include "geoposed/core/error.hpp"

namespace geoposed::bench {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Index of the stamp of `sorted` nearest to t (the first on a tie, as numpy's argmin).
std::size_t nearest(const std::vector<TimestampNs>& sorted, TimestampNs t) {
  const auto it = std::lower_bound(sorted.begin(), sorted.end(), t);
  if (it == sorted.begin()) return 0;
  if (it == sorted.end()) return sorted.size() - 1;
  const std::size_t j = static_cast<std::size_t>(it - sorted.begin());
  return (t - sorted[j - 1]) <= (sorted[j] - t) ? j - 1 : j;
}

double angle_deg(const Eigen::Quaterniond& q) {
  return 2.0 * std::atan2(q.vec().norm(), std::abs(q.w())) * kRadToDeg;
}

}  // namespace

MatchedIndices match_timestamps(const std::vector<TimestampNs>& ref_stamps,
                                const std::vector<TimestampNs>& est_stamps,
                                DurationNs max_diff_ns) {
  MatchedIndices m;
  if (ref_stamps.empty() || est_stamps.empty()) return m;
  // evo iterates over the shorter trajectory; the estimate when both are as long.
  const bool ref_shorter = ref_stamps.size() < est_stamps.size();
  const std::vector<TimestampNs>& shorter = ref_shorter ? ref_stamps : est_stamps;
  const std::vector<TimestampNs>& longer = ref_shorter ? est_stamps : ref_stamps;
  for (std::size_t i = 0; i < shorter.size(); ++i) {
    const std::size_t j = nearest(longer, shorter[i]);
    const DurationNs diff = longer[j] > shorter[i] ? longer[j] - shorter[i] : shorter[i] - longer[j];
    if (diff > max_diff_ns) continue;
    m.ref.push_back(ref_shorter ? i : j);
    m.est.push_back(ref_shorter ? j : i);
  }
  return m;
}

std::vector<std::pair<std::size_t, std::size_t>> pairs_by_path(
    const std::vector<Eigen::Vector3d>& positions, double delta_m) {
  std::vector<std::size_t> ids;
  double path = 0.0;
  for (std::size_t k = 0; k < positions.size(); ++k) {
    if (k > 0) path += (positions[k] - positions[k - 1]).norm();
    if (path >= delta_m) {
      ids.push_back(k);
      path = 0.0;
    }
  }
  std::vector<std::pair<std::size_t, std::size_t>> out;
  for (std::size_t k = 1; k < ids.size(); ++k) out.emplace_back(ids[k - 1], ids[k]);
  return out;
}

PairStats pair_stats(std::vector<double> v) {
  PairStats s;
  s.count = v.size();
  if (v.empty()) {
    s.rmse = s.mean = s.median = s.std = s.min = s.max = s.sse = kNaN;
    return s;
  }
  const double n = static_cast<double>(v.size());
  double sum = 0, sse = 0;
  for (double x : v) {
    sum += x;
    sse += x * x;
  }
  s.mean = sum / n;
  s.sse = sse;
  s.rmse = std::sqrt(sse / n);
  double var = 0;
  for (double x : v) var += (x - s.mean) * (x - s.mean);
  s.std = std::sqrt(var / n);
  std::sort(v.begin(), v.end());
  s.min = v.front();
  s.max = v.back();
  const std::size_t mid = v.size() / 2;
  s.median = v.size() % 2 == 1 ? v[mid] : 0.5 * (v[mid - 1] + v[mid]);
  return s;
}

PairsReport evaluate_pairs(const TumTrajectory& estimate, const TumTrajectory& reference,
                           const PairsOptions& options) {
  PairsReport r;
  r.options = options;
  r.estimate_file = estimate.file;
  r.reference_file = reference.file;
  r.estimate_rows = estimate.poses.size();
  r.reference_rows = reference.poses.size();

  std::vector<TimestampNs> ts_ref, ts_est;
  for (const StampedPose& p : reference.poses) ts_ref.push_back(p.t_ns);
  for (const StampedPose& p : estimate.poses) ts_est.push_back(p.t_ns);
  const MatchedIndices m = match_timestamps(ts_ref, ts_est, options.max_diff_ns);
  if (m.ref.empty())
    throw InputError(estimate.file,
                     fmt::format("no timestamp within {} s of one of {} (estimate {} .. {} s, "
                                 "reference {} .. {} s): nothing to compare",
                                 format_seconds(options.max_diff_ns), reference.file.string(),
                                 format_seconds(ts_est.front()), format_seconds(ts_est.back()),
                                 format_seconds(ts_ref.front()), format_seconds(ts_ref.back())));
  r.matched = m.ref.size();

  std::vector<Eigen::Vector3d> p_ref, p_est;
  for (std::size_t k = 0; k < r.matched; ++k) {
    p_ref.push_back(reference.poses[m.ref[k]].pose.p);
    p_est.push_back(estimate.poses[m.est[k]].pose.p);
  }
  try {
    r.alignment = align(p_est, p_ref, options.alignment);
  } catch (const std::invalid_argument& e) {
    throw InputError(estimate.file, fmt::format("--align {}: {} ({} poses matched {})",
                                                to_string(options.alignment), e.what(),
                                                r.matched, reference.file.string()));
  }
  if (r.alignment.degenerate)
    r.notes.push_back("the matched positions do not determine the alignment (e.g. collinear): "
                      "evo refuses this case ('Degenerate covariance rank')");

  std::vector<double> ape, rot;
  for (std::size_t k = 0; k < r.matched; ++k) {
    const Pose& Q = reference.poses[m.ref[k]].pose;
    const Pose& P0 = estimate.poses[m.est[k]].pose;
    const Pose P{r.alignment.apply(P0.q), r.alignment.apply(P0.p)};
    r.t_ns.push_back(reference.poses[m.ref[k]].t_ns);
    r.T_ref.push_back(Q);
    r.T_est.push_back(P);
    ape.push_back((P.p - Q.p).norm());
    rot.push_back(angle_deg(Q.q.conjugate() * P.q));
  }
  r.ape_error_m = ape;
  r.rotation_error_deg = rot;
  r.ape_m = pair_stats(ape);
  r.rotation_deg = pair_stats(rot);

  std::vector<Eigen::Vector3d> path;
  for (const Pose& T : options.pairs_from_reference ? r.T_ref : r.T_est) path.push_back(T.p);
  for (double delta : options.rpe_deltas_m) {
    PairsRpe w;
    w.delta_m = delta;
    w.ids = pairs_by_path(path, delta);
    w.pairs = w.ids.size();
    std::vector<double> te, re;
    for (const auto& [i, j] : w.ids) {
      const Pose Q_rel = r.T_ref[i].inverse() * r.T_ref[j];
      const Pose P_rel = r.T_est[i].inverse() * r.T_est[j];
      const Pose E = Q_rel.inverse() * P_rel;
      te.push_back(E.p.norm());
      re.push_back(angle_deg(E.q));
    }
    w.translation_m = pair_stats(te);
    w.rotation_deg = pair_stats(re);
    if (w.pairs == 0)
      r.notes.push_back(fmt::format("RPE delta {} m: no pairs (the path is shorter than twice "
                                    "the delta); evo fails with 'empty index list'",
                                    delta));
    r.rpe.push_back(std::move(w));
  }
  return r;
}

}  // namespace geoposed::bench
