#include "geoposed/bench/report.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <numbers>

namespace geoposed::bench {
namespace {

using nlohmann::ordered_json;

ordered_json num(double x) { return std::isfinite(x) ? ordered_json(x) : ordered_json(nullptr); }
template <typename T>
ordered_json opt(const std::optional<T>& x) {
  return x ? num(*x) : ordered_json(nullptr);
}

ordered_json stats_json(const ErrorStats& s) {
  return {{"count", s.count},
          {"rmse", num(s.rmse)},
          {"mean", num(s.mean)},
          {"median", num(s.median)},
          {"max", num(s.max)}};
}

ordered_json alignment_json(const Alignment& a) {
  ordered_json R = ordered_json::array();
  for (int r = 0; r < 3; ++r) R.push_back({a.R(r, 0), a.R(r, 1), a.R(r, 2)});
  return {{"method", to_string(a.method)},
          {"translation_m", {a.t.x(), a.t.y(), a.t.z()}},
          {"rotation", R},
          {"rotation_angle_deg", a.angle_rad() * 180.0 / std::numbers::pi},
          {"yaw_deg", a.yaw_rad() * 180.0 / std::numbers::pi},
          {"scale", a.scale},
          {"degenerate", a.degenerate},
          {"rotation_from_orientations", a.rotation_from_orientations}};
}

ordered_json nees_stats_json(const NeesStats& s) {
  ordered_json j = {{"dof", s.dof},
                    {"count", s.count},
                    {"mean", num(s.mean)},
                    {"median", num(s.median)},
                    {"fraction_in_band95", num(s.fraction_in_band)},
                    {"coverage95", num(s.coverage95)}};
  return j;
}

ordered_json band_json(const Band& b) { return {num(b.lower), num(b.upper)}; }

std::string f(double x, int prec = 3) {
  return std::isfinite(x) ? fmt::format("{:.{}f}", x, prec) : std::string("-");
}

}  // namespace

ordered_json to_json(const RunReport& r) {
  ordered_json j;
  j["schema"] = "geoposed-bench-run";
  j["schema_version"] = kReportSchemaVersion;
  j["session"] = r.session.string();
  j["result_dir"] = r.result_dir.string();
  j["options"] = {{"align", to_string(r.options.alignment)},
                  {"rpe_distances_m", r.options.rpe_distances_m},
                  {"max_gap_ms", static_cast<double>(r.options.max_gap_ns) * 1e-6},
                  {"camera_timeshift", r.options.camera_timeshift}};
  j["ground_truth"] = {{"rows", r.truth_rows},
                       {"skipped", r.truth_skipped},
                       {"has_velocity", r.truth_has_velocity},
                       {"has_biases", r.truth_has_biases}};
  ordered_json trajs = ordered_json::object();
  for (const TrajectoryReport& t : r.trajectories) {
    ordered_json tj;
    tj["file"] = t.file.string();
    tj["frame"] = t.frame;
    tj["oriented"] = t.oriented;
    tj["rows"] = t.rows;
    tj["associated"] = t.associated;
    tj["unassociated"] = {{"outside_truth_span", t.outside_span}, {"truth_gap", t.gap}};
    tj["error"] = t.error.empty() ? ordered_json(nullptr) : ordered_json(t.error);
    tj["alignment"] = alignment_json(t.alignment);
    ordered_json ate = {{"position_m", stats_json(t.ate.position)},
                        {"horizontal_m", stats_json(t.ate.horizontal)},
                        {"vertical_m", stats_json(t.ate.vertical)}};
    tj["ate"] = ate;
    if (t.oriented) {
      tj["rotation_deg"] = {{"angle", stats_json(t.ate.rotation)},
                            {"tilt", stats_json(t.ate.tilt)},
                            {"yaw", stats_json(t.ate.yaw)},
                            {"roll", stats_json(t.ate.roll)},
                            {"pitch", stats_json(t.ate.pitch)}};
    } else {
      tj["rotation_deg"] = nullptr;
    }
    ordered_json rpe = ordered_json::array();
    for (const RpeWindow& w : t.rpe) {
      ordered_json wj = {{"distance_m", w.distance_m},
                         {"pairs", w.translation_m.count},
                         {"translation_m", stats_json(w.translation_m)},
                         {"translation_pct", stats_json(w.translation_pct)}};
      if (t.oriented) {
        wj["rotation_deg"] = stats_json(w.rotation_deg);
        wj["rotation_deg_per_100m"] = stats_json(w.rotation_deg_per_100m);
      }
      rpe.push_back(wj);
    }
    tj["rpe"] = rpe;
    trajs[t.name] = tj;
  }
  j["trajectories"] = trajs;
  if (r.nees) {
    const NeesReport& n = *r.nees;
    j["nees"] = {
        {"covariance_rows", n.cov_rows},
        {"evaluated_rows", n.evaluated},
        {"rows_without_covariance", n.without_covariance},
        {"rows_not_positive_definite", n.not_positive_definite},
        {"single_sample_band95",
         {{"3", band_json(average_nees_band(1, 3))},
          {"6", band_json(average_nees_band(1, 6))},
          {"15", band_json(average_nees_band(1, 15))}}},
        {"position", nees_stats_json(n.position)},
        {"orientation", nees_stats_json(n.orientation)},
        {"pose", nees_stats_json(n.pose)},
        {"full", n.full_available ? nees_stats_json(n.full) : ordered_json(nullptr)},
        {"full_unavailable_reason",
         n.full_available ? ordered_json(nullptr) : ordered_json(n.full_unavailable_reason)},
        {"position_coverage95", num(n.position.coverage95)}};
  } else {
    j["nees"] = nullptr;
  }
  if (r.runtime) {
    j["runtime"] = {{"wall_time_s", opt(r.runtime->wall_time_s)},
                    {"session_duration_s", opt(r.runtime->session_duration_s)},
                    {"real_time_factor", opt(r.runtime->real_time_factor)},
                    {"replay_summary", r.runtime->summary}};
  } else {
    j["runtime"] = nullptr;
  }
  j["absent"] = r.absent;
  j["notes"] = r.notes;
  return j;
}

ordered_json to_json(const BatchReport& b) {
  ordered_json j;
  j["schema"] = "geoposed-bench-batch";
  j["schema_version"] = kReportSchemaVersion;
  const BatchOptions& o = b.options;
  j["options"] = {{"scenarios", o.scenarios},
                  {"profiles", o.profiles},
                  {"seeds", o.seeds},
                  {"duration_s", opt(o.duration_s)},
                  {"no_slam", o.no_slam},
                  {"config", o.config.empty() ? ordered_json(nullptr) : ordered_json(o.config.string())},
                  {"no_camera", o.no_camera},
                  {"work_dir", o.work_dir.string()},
                  {"executable", o.executable.string()},
                  {"align", to_string(o.evaluate.alignment)},
                  {"rpe_distances_m", o.evaluate.rpe_distances_m}};
  ordered_json runs = ordered_json::array();
  for (const RunRecord& r : b.runs) {
    ordered_json rj = {
        {"scenario", r.scenario},
        {"profile", r.profile.empty() ? ordered_json(nullptr) : ordered_json(r.profile)},
        {"seed", r.seed},
        {"session", r.session.string()},
        {"result_dir", r.result_dir.string()},
        {"ok", r.ok},
        {"error", r.error.empty() ? ordered_json(nullptr) : ordered_json(r.error)}};
    rj["device"] = r.device;
    rj["report"] = r.report ? to_json(*r.report) : ordered_json(nullptr);
    runs.push_back(rj);
  }
  j["runs"] = runs;
  ordered_json scen = ordered_json::array();
  for (const ScenarioAggregate& s : b.scenarios) {
    ordered_json sj = {
        {"scenario", s.scenario},
        {"profile", s.profile.empty() ? ordered_json(nullptr) : ordered_json(s.profile)},
        {"runs", s.runs},
        {"runs_ok", s.runs_ok}};
    sj["filter_over_gnss_ate"] = {{"runs", s.ate_ratio.runs},
                                  {"mean", num(s.ate_ratio.mean)},
                                  {"max", num(s.ate_ratio.max)},
                                  {"runs_worse_than_gnss", s.ate_ratio.worse_than_gnss}};
    ordered_json means = ordered_json::object();
    for (const MeanMetric& m : s.means) means[m.name] = {{"mean", num(m.mean)}, {"runs", m.runs}};
    sj["mean_over_runs"] = means;
    ordered_json nees = ordered_json::object();
    for (std::size_t i = 0; i < s.nees.size(); ++i) {
      const AverageNees& a = s.nees[i];
      nees[s.nees_names[i]] = {
          {"dof", a.dof},
          {"runs", a.runs},
          {"anees", num(a.anees)},
          {"band95", a.runs ? band_json(a.band) : ordered_json(nullptr)},
          {"in_band", a.runs ? ordered_json(a.in_band) : ordered_json(nullptr)},
          {"common_steps", a.common_steps},
          {"fraction_steps_in_band", num(a.fraction_steps_in_band)}};
    }
    sj["nees"] = nees;
    sj["position_coverage95"] = {{"rows", s.coverage_rows}, {"fraction", num(s.coverage95)}};
    ordered_json targets = ordered_json::array();
    for (const TargetResult& t : s.targets)
      targets.push_back({{"name", t.name},
                         {"requirement", t.requirement},
                         {"value", t.evaluated ? num(t.value) : ordered_json(nullptr)},
                         {"evaluated", t.evaluated},
                         {"pass", t.evaluated ? ordered_json(t.pass) : ordered_json(nullptr)}});
    sj["targets"] = targets;
    scen.push_back(sj);
  }
  j["scenarios"] = scen;
  j["all_runs_ok"] = b.all_runs_ok();
  j["all_targets_pass"] = b.all_targets_pass();
  return j;
}

std::string format_table(const RunReport& r) {
  std::string s;
  s += fmt::format("geoposed bench: {} vs {}\n", r.result_dir.string(), r.session.string());
  s += fmt::format("alignment: {}   ground truth: {} rows\n\n", to_string(r.options.alignment),
                   r.truth_rows);
  s += fmt::format(
      "{:<10} {:>6} {:>6} | {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} | {:>7} {:>7} {:>7} {:>7} {:>7}\n",
      "ATE", "rows", "assoc", "rmse m", "mean m", "median m", "max m", "horiz m", "vert m",
      "rot deg", "tilt", "yaw", "roll", "pitch");
  for (const TrajectoryReport& t : r.trajectories) {
    if (!t.error.empty()) {
      s += fmt::format("{:<10} {:>6} {:>6} | not evaluated: {}\n", t.name, t.rows, t.associated,
                       t.error);
      continue;
    }
    const AteResult& a = t.ate;
    s += fmt::format(
        "{:<10} {:>6} {:>6} | {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} | {:>7} {:>7} {:>7} {:>7} "
        "{:>7}\n",
        t.name, t.rows, t.associated, f(a.position.rmse), f(a.position.mean), f(a.position.median),
        f(a.position.max), f(a.horizontal.rmse), f(a.vertical.rmse),
        t.oriented ? f(a.rotation.rmse) : "-", t.oriented ? f(a.tilt.rmse) : "-",
        t.oriented ? f(a.yaw.rmse) : "-", t.oriented ? f(a.roll.rmse) : "-",
        t.oriented ? f(a.pitch.rmse) : "-");
  }
  s += "(rotation columns: RMS in degrees; tilt = combined roll/pitch, yaw = heading)\n";
  for (const TrajectoryReport& t : r.trajectories) {
    if (t.alignment.method != AlignmentMethod::kNone && t.error.empty())
      s += fmt::format(
          "alignment {}: t = [{:.3f}, {:.3f}, {:.3f}] m, yaw {:.3f} deg, angle {:.3f} deg, scale "
          "{:.6f}{}\n",
          t.name, t.alignment.t.x(), t.alignment.t.y(), t.alignment.t.z(),
          t.alignment.yaw_rad() * 180 / std::numbers::pi,
          t.alignment.angle_rad() * 180 / std::numbers::pi, t.alignment.scale,
          t.alignment.rotation_from_orientations ? " (degenerate: rotation from orientations)"
          : t.alignment.degenerate               ? " (degenerate)"
                                                 : "");
    if (t.outside_span + t.gap > 0)
      s += fmt::format("{}: {} rows not associated ({} outside the truth span, {} in truth gaps)\n",
                       t.name, t.outside_span + t.gap, t.outside_span, t.gap);
  }
  s += fmt::format("\n{:<10} {:>8} {:>6} | {:>9} {:>9} {:>9} | {:>9} {:>11}\n", "RPE", "window",
                   "pairs", "trans m", "trans %", "max %", "rot deg", "deg/100m");
  for (const TrajectoryReport& t : r.trajectories)
    for (const RpeWindow& w : t.rpe)
      s += fmt::format("{:<10} {:>7}m {:>6} | {:>9} {:>9} {:>9} | {:>9} {:>11}\n", t.name,
                       w.distance_m, w.translation_m.count, f(w.translation_m.rmse),
                       f(w.translation_pct.mean), f(w.translation_pct.max),
                       t.oriented ? f(w.rotation_deg.rmse) : "-",
                       t.oriented ? f(w.rotation_deg_per_100m.mean) : "-");
  s += "(trans m and rot deg: RMS; trans %: mean and max of 100 * error / window)\n";
  if (r.nees) {
    const NeesReport& n = *r.nees;
    s += fmt::format("\n{:<12} {:>4} {:>6} {:>9} {:>9} {:>12} {:>11}\n", "NEES", "dof", "rows",
                     "mean", "median", "in 95% band", "coverage95");
    auto row = [&](const char* name, const NeesStats& st) {
      s += fmt::format("{:<12} {:>4} {:>6} {:>9} {:>9} {:>12} {:>11}\n", name, st.dof, st.count,
                       f(st.mean), f(st.median), f(st.fraction_in_band), f(st.coverage95));
    };
    row("position", n.position);
    row("orientation", n.orientation);
    row("pose", n.pose);
    if (n.full_available)
      row("full", n.full);
    else
      s += fmt::format("full 15-dof: not computed: {}\n", n.full_unavailable_reason);
    if (n.without_covariance || n.not_positive_definite)
      s += fmt::format("NEES: {} rows without a covariance row, {} not positive definite\n",
                       n.without_covariance, n.not_positive_definite);
  }
  if (r.runtime)
    s += fmt::format("\nruntime: wall {} s, session {} s, real-time factor {}\n",
                     r.runtime->wall_time_s ? f(*r.runtime->wall_time_s) : "-",
                     r.runtime->session_duration_s ? f(*r.runtime->session_duration_s) : "-",
                     r.runtime->real_time_factor ? f(*r.runtime->real_time_factor, 2) : "-");
  if (!r.absent.empty()) {
    s += "\nabsent:";
    for (const std::string& a : r.absent) s += " " + a;
    s += "\n";
  }
  for (const std::string& note : r.notes) s += "note: " + note + "\n";
  return s;
}

std::string format_table(const BatchReport& b) {
  std::string s;
  s += fmt::format("{:<24} {:>5} {:>6} {:>10} {:>10} {:>10} {:>10} {:>10} {:>8}\n", "run", "seed",
                   "ok", "filter m", "tilt deg", "yaw deg", "gnss m", "pose NEES", "RTF");
  for (const RunRecord& r : b.runs) {
    const std::string name = r.profile.empty() ? r.scenario : r.scenario + "/" + r.profile;
    std::string fm = "-", tilt = "-", yaw = "-", gm = "-", ne = "-", rtf = "-";
    if (r.report) {
      if (const TrajectoryReport* t = r.report->trajectory("filter"); t && t->error.empty()) {
        fm = f(t->ate.position.rmse);
        tilt = f(t->ate.tilt.rmse);
        yaw = f(t->ate.yaw.rmse);
      }
      if (const TrajectoryReport* t = r.report->trajectory("gnss"); t && t->error.empty())
        gm = f(t->ate.position.rmse);
      if (r.report->nees) ne = f(r.report->nees->pose.mean);
      if (r.report->runtime && r.report->runtime->real_time_factor)
        rtf = f(*r.report->runtime->real_time_factor, 1);
    }
    s += fmt::format("{:<24} {:>5} {:>6} {:>10} {:>10} {:>10} {:>10} {:>10} {:>8}\n", name, r.seed,
                     r.ok ? "yes" : "FAILED", fm, tilt, yaw, gm, ne, rtf);
    if (!r.ok) s += "  " + r.error + "\n";
  }
  for (const ScenarioAggregate& a : b.scenarios) {
    s += fmt::format("\nscenario {}{}: {} of {} runs ok\n", a.scenario,
                     a.profile.empty() ? "" : ", profile " + a.profile, a.runs_ok, a.runs);
    if (a.ate_ratio.runs)
      s += fmt::format("  {:<40} {:>10}  (mean of {} runs; max {}, {} runs worse than GNSS)\n",
                       "filter ATE / GNSS-only ATE", f(a.ate_ratio.mean, 4), a.ate_ratio.runs,
                       f(a.ate_ratio.max, 3), a.ate_ratio.worse_than_gnss);
    for (const MeanMetric& m : a.means)
      if (m.name.find("rpe.") == std::string::npos && m.name.find(".max_m") == std::string::npos)
        s += fmt::format("  {:<40} {:>10}  (mean of {} runs)\n", m.name, f(m.mean, 4), m.runs);
    for (std::size_t i = 0; i < a.nees.size(); ++i) {
      const AverageNees& n = a.nees[i];
      if (n.runs == 0) continue;
      s += fmt::format(
          "  ANEES {:<12} dof {:>2}: {:>8} band [{:.3f}, {:.3f}] {}; steps in band {} of {}\n",
          a.nees_names[i], n.dof, f(n.anees), n.band.lower, n.band.upper,
          n.in_band ? "inside" : "OUTSIDE", f(n.fraction_steps_in_band), n.common_steps);
    }
    for (const TargetResult& t : a.targets)
      s += fmt::format("  target {:<24} {:>10}  {:<6} {}\n", t.name,
                       t.evaluated ? f(t.value, 4) : "-",
                       !t.evaluated ? "n/a"
                       : t.pass     ? "PASS"
                                    : "FAIL",
                       t.requirement);
  }
  s += format_summary(b);
  return s;
}

std::string format_summary(const BatchReport& b) {
  auto mean = [](const ScenarioAggregate& a, const std::string& name) {
    for (const MeanMetric& m : a.means)
      if (m.name == name) return m.mean;
    return std::numeric_limits<double>::quiet_NaN();
  };
  std::string s =
      "\nsummary (means over the runs; ANEES pos 3 dof, full 15 dof; cov95 = position coverage)\n";
  s += fmt::format(
      "{:<16} {:<8} {:>5} | {:>8} {:>8} {:>6} {:>6} | {:>7} {:>7} | {:>6} {:>6} | {:>6} {:>6} "
      "{:>6}\n",
      "scenario", "profile", "ok", "filter m", "gnss m", "ratio", "max", "vert m", "gnss v", "tilt",
      "yaw", "pos", "full", "cov95");
  for (const ScenarioAggregate& a : b.scenarios) {
    const double full =
        a.nees.size() > 3 ? a.nees[3].anees : std::numeric_limits<double>::quiet_NaN();
    const double pos = a.nees.empty() ? std::numeric_limits<double>::quiet_NaN() : a.nees[0].anees;
    s += fmt::format(
        "{:<16} {:<8} {:>5} | {:>8} {:>8} {:>6} {:>6} | {:>7} {:>7} | {:>6} {:>6} | {:>6} {:>6} "
        "{:>6}\n",
        a.scenario, a.profile.empty() ? "-" : a.profile, fmt::format("{}/{}", a.runs_ok, a.runs),
        f(mean(a, "filter.ate.position.rmse_m"), 2), f(mean(a, "gnss.ate.position.rmse_m"), 2),
        f(a.ate_ratio.mean, 2), f(a.ate_ratio.max, 2), f(mean(a, "filter.ate.vertical.rmse_m"), 2),
        f(mean(a, "gnss.ate.vertical.rmse_m"), 2), f(mean(a, "filter.tilt.rmse_deg"), 2),
        f(mean(a, "filter.yaw.rmse_deg"), 1), f(pos, 2), f(full, 1), f(a.coverage95, 3));
  }
  return s;
}

}  // namespace geoposed::bench
