#include "geoposed/bench/markdown.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "geoposed/bench/report.hpp"

namespace geoposed::bench {
namespace {

using nlohmann::ordered_json;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

ordered_json num(double x) { return std::isfinite(x) ? ordered_json(x) : ordered_json(nullptr); }

std::string f(double x, int prec = 4) {
  return std::isfinite(x) ? fmt::format("{:.{}f}", x, prec) : std::string("-");
}

// evo's statistics, keys suffixed with the unit: {"count", "rmse_m", "mean_m", ...}.
ordered_json pair_stats_json(const PairStats& s, const std::string& unit) {
  return {{"count", s.count},
          {"rmse_" + unit, num(s.rmse)},
          {"mean_" + unit, num(s.mean)},
          {"median_" + unit, num(s.median)},
          {"std_" + unit, num(s.std)},
          {"min_" + unit, num(s.min)},
          {"max_" + unit, num(s.max)},
          {"sse_" + unit + "2", num(s.sse)}};
}

std::string md_stats_row(const std::string& what, const PairStats& s, int prec) {
  return fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} |\n", what, s.count, f(s.rmse, prec),
                     f(s.mean, prec), f(s.median, prec), f(s.std, prec), f(s.min, prec),
                     f(s.max, prec));
}

double mean_of(const ScenarioAggregate& a, const std::string& name) {
  for (const MeanMetric& m : a.means)
    if (m.name == name) return m.mean;
  return kNaN;
}

}  // namespace

ordered_json to_json(const PairsReport& r) {
  ordered_json j;
  j["schema"] = "geoposed-bench-pairs";
  j["schema_version"] = kReportSchemaVersion;
  j["estimate"] = {{"file", r.estimate_file.string()}, {"rows", r.estimate_rows}};
  j["reference"] = {{"file", r.reference_file.string()}, {"rows", r.reference_rows}};
  j["options"] = {{"align", to_string(r.options.alignment)},
                  {"max_diff_s", static_cast<double>(r.options.max_diff_ns) * 1e-9},
                  {"rpe_deltas_m", r.options.rpe_deltas_m},
                  {"rpe_pairs_from", r.options.pairs_from_reference ? "reference" : "estimate"}};
  j["matched"] = r.matched;
  ordered_json R = ordered_json::array();
  for (int i = 0; i < 3; ++i)
    R.push_back({r.alignment.R(i, 0), r.alignment.R(i, 1), r.alignment.R(i, 2)});
  j["alignment"] = {{"method", to_string(r.alignment.method)},
                    {"translation_m", {r.alignment.t.x(), r.alignment.t.y(), r.alignment.t.z()}},
                    {"rotation", R},
                    {"rotation_angle_deg", r.alignment.angle_rad() * 180.0 / std::numbers::pi},
                    {"scale", r.alignment.scale},
                    {"degenerate", r.alignment.degenerate}};
  j["ate"] = pair_stats_json(r.ape_m, "m");
  j["rotation"] = pair_stats_json(r.rotation_deg, "deg");
  ordered_json rpe = ordered_json::array();
  for (const PairsRpe& w : r.rpe)
    rpe.push_back({{"delta_m", w.delta_m},
                   {"pairs", w.pairs},
                   {"translation", pair_stats_json(w.translation_m, "m")},
                   {"rotation", pair_stats_json(w.rotation_deg, "deg")}});
  j["rpe"] = rpe;
  j["notes"] = r.notes;
  return j;
}

std::string format_table(const PairsReport& r) {
  std::string s = fmt::format("estimate  {} ({} rows)\nreference {} ({} rows)\n",
                              r.estimate_file.string(), r.estimate_rows,
                              r.reference_file.string(), r.reference_rows);
  s += fmt::format("matched {} (max diff {} s), align {}", r.matched,
                   f(static_cast<double>(r.options.max_diff_ns) * 1e-9, 3),
                   to_string(r.alignment.method));
  if (r.alignment.method == AlignmentMethod::kSim3)
    s += fmt::format(" (scale {})", f(r.alignment.scale, 6));
  s += "\n\n";
  s += fmt::format("{:<22} {:>6} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10}\n", "", "n", "rmse",
                   "mean", "median", "std", "min", "max");
  auto row = [&](const std::string& name, const PairStats& st) {
    s += fmt::format("{:<22} {:>6} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10}\n", name, st.count,
                     f(st.rmse), f(st.mean), f(st.median), f(st.std), f(st.min), f(st.max));
  };
  row("APE [m]", r.ape_m);
  row("rotation [deg]", r.rotation_deg);
  for (const PairsRpe& w : r.rpe) {
    row(fmt::format("RPE {} m [m]", w.delta_m), w.translation_m);
    row(fmt::format("RPE {} m [deg]", w.delta_m), w.rotation_deg);
  }
  for (const std::string& n : r.notes) s += "note: " + n + "\n";
  return s;
}

std::string format_markdown(const PairsReport& r) {
  std::string s = "## bench: `" + r.estimate_file.filename().string() + "` against `" +
                  r.reference_file.filename().string() + "`\n\n";
  s += fmt::format("Estimate `{}` ({} rows), reference `{}` ({} rows): {} matched within {} s; "
                   "alignment `{}`",
                   r.estimate_file.string(), r.estimate_rows, r.reference_file.string(),
                   r.reference_rows, r.matched,
                   f(static_cast<double>(r.options.max_diff_ns) * 1e-9, 3),
                   to_string(r.alignment.method));
  if (r.alignment.method == AlignmentMethod::kSim3)
    s += fmt::format(" (scale {})", f(r.alignment.scale, 6));
  s += fmt::format("; RPE pairs on the {}'s path.\n\n",
                   r.options.pairs_from_reference ? "reference" : "estimate");
  s += "| metric | n | rmse | mean | median | std | min | max |\n";
  s += "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n";
  s += md_stats_row("APE translation [m]", r.ape_m, 4);
  s += md_stats_row("rotation error [deg]", r.rotation_deg, 3);
  for (const PairsRpe& w : r.rpe) {
    s += md_stats_row(fmt::format("RPE {} m translation [m]", w.delta_m), w.translation_m, 4);
    s += md_stats_row(fmt::format("RPE {} m rotation [deg]", w.delta_m), w.rotation_deg, 3);
  }
  if (!r.notes.empty()) {
    s += "\n";
    for (const std::string& n : r.notes) s += "- " + n + "\n";
  }
  return s;
}

std::string format_markdown(const RunReport& r) {
  std::string s = "## bench: `" + r.result_dir.string() + "` against `" + r.session.string() +
                  "`\n\n";
  s += fmt::format("Alignment `{}`; errors against the session's ground truth.\n\n",
                   to_string(r.options.alignment));
  s += "| trajectory | rows | associated | ATE rmse [m] | ATE mean [m] | ATE max [m] | "
       "horizontal rmse [m] | vertical rmse [m] | rotation rmse [deg] | tilt rmse [deg] | "
       "yaw rmse [deg] |\n";
  s += "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n";
  for (const TrajectoryReport& t : r.trajectories) {
    if (!t.error.empty()) {
      s += fmt::format("| {} | {} | {} | - | - | - | - | - | - | - | - |\n", t.name, t.rows,
                       t.associated);
      continue;
    }
    const AteResult& a = t.ate;
    s += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", t.name, t.rows,
                     t.associated, f(a.position.rmse), f(a.position.mean), f(a.position.max),
                     f(a.horizontal.rmse), f(a.vertical.rmse),
                     a.oriented ? f(a.rotation.rmse, 3) : "-", a.oriented ? f(a.tilt.rmse, 3) : "-",
                     a.oriented ? f(a.yaw.rmse, 3) : "-");
  }
  if (r.nees) {
    const NeesReport& n = *r.nees;
    s += "\n| NEES | dof | rows | mean | median | in 95% band | coverage 95% |\n";
    s += "| --- | ---: | ---: | ---: | ---: | ---: | ---: |\n";
    auto row = [&](const char* name, const NeesStats& st) {
      s += fmt::format("| {} | {} | {} | {} | {} | {} | {} |\n", name, st.dof, st.count,
                       f(st.mean, 3), f(st.median, 3), f(st.fraction_in_band, 3),
                       f(st.coverage95, 3));
    };
    row("position", n.position);
    row("orientation", n.orientation);
    row("pose", n.pose);
    if (n.full_available) row("full", n.full);
  }
  if (r.runtime && r.runtime->real_time_factor)
    s += fmt::format("\nReal-time factor {}.\n", f(*r.runtime->real_time_factor, 2));
  if (!r.absent.empty()) {
    s += "\nAbsent:";
    for (const std::string& a : r.absent) s += " `" + a + "`";
    s += "\n";
  }
  return s;
}

std::string format_markdown(const BatchReport& b) {
  std::string s = "## bench batch\n\n";
  s += fmt::format("Scenarios {}; seeds", b.options.scenarios.size());
  for (std::size_t i = 0; i < b.options.seeds.size(); ++i)
    s += (i ? "," : " ") + std::to_string(b.options.seeds[i]);
  s += fmt::format("; alignment `{}`{}.\n\n", to_string(b.options.evaluate.alignment),
                   b.options.no_slam ? "; no SLAM" : "");
  s += "| scenario | profile | runs ok | filter ATE [m] | GNSS ATE [m] | filter/GNSS | "
       "filter vertical [m] | tilt [deg] | yaw [deg] | ANEES pos (3) | ANEES full (15) | "
       "pos. coverage 95% |\n";
  s += "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n";
  for (const ScenarioAggregate& a : b.scenarios) {
    const double pos = a.nees.empty() ? kNaN : a.nees[0].anees;
    const double full = a.nees.size() > 3 ? a.nees[3].anees : kNaN;
    s += fmt::format("| {} | {} | {}/{} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
                     a.scenario, a.profile.empty() ? "-" : a.profile, a.runs_ok, a.runs,
                     f(mean_of(a, "filter.ate.position.rmse_m"), 3),
                     f(mean_of(a, "gnss.ate.position.rmse_m"), 3), f(a.ate_ratio.mean, 2),
                     f(mean_of(a, "filter.ate.vertical.rmse_m"), 3),
                     f(mean_of(a, "filter.tilt.rmse_deg"), 2), f(mean_of(a, "filter.yaw.rmse_deg"), 2),
                     f(pos, 2), f(full, 2), f(a.coverage95, 3));
  }
  s += "\nPer run (filter ATE RMSE [m], yaw RMSE [deg]):\n\n";
  s += "| scenario | profile | seed | ok | filter ATE [m] | yaw [deg] | camera ATE [m] |\n";
  s += "| --- | --- | ---: | --- | ---: | ---: | ---: |\n";
  for (const RunRecord& run : b.runs) {
    double ate = kNaN, yaw = kNaN, cam = kNaN;
    if (run.report) {
      if (const TrajectoryReport* t = run.report->trajectory("filter"); t && t->error.empty()) {
        ate = t->ate.position.rmse;
        yaw = t->ate.yaw.rmse;
      }
      if (const TrajectoryReport* t = run.report->trajectory("camera"); t && t->error.empty())
        cam = t->ate.position.rmse;
    }
    s += fmt::format("| {} | {} | {} | {} | {} | {} | {} |\n", run.scenario,
                     run.profile.empty() ? "-" : run.profile, run.seed, run.ok ? "yes" : "no",
                     f(ate, 3), f(yaw, 2), f(cam, 3));
  }
  return s;
}

}  // namespace geoposed::bench
