#include "geoposed/bench/batch.hpp"

#include <fmt/format.h>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <ostream>
#include <stdexcept>

#include "geoposed/core/error.hpp"
#include "geoposed/fusion/chi_square.hpp"
#include "child_process.hpp"

namespace geoposed::bench {
namespace {

namespace fs = std::filesystem;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::uint64_t parse_u64(const std::string& s, const std::string& whole) {
  std::uint64_t v = 0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || ptr != s.data() + s.size())
    throw std::invalid_argument("seeds '" + whole + "': '" + s + "' is not a non-negative integer");
  return v;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : " ") + x;
  return s;
}

void add_mean(std::vector<MeanMetric>& out, const std::string& name, const std::vector<double>& v) {
  MeanMetric m;
  m.name = name;
  double sum = 0;
  for (double x : v)
    if (std::isfinite(x)) {
      sum += x;
      ++m.runs;
    }
  if (m.runs == 0) return;
  m.mean = sum / static_cast<double>(m.runs);
  out.push_back(m);
}

AverageNees average_nees(std::size_t dof, const std::vector<const std::vector<TimestampNs>*>& times,
                         const std::vector<const std::vector<double>*>& values) {
  AverageNees a;
  a.dof = dof;
  double sum = 0;
  std::map<TimestampNs, std::pair<std::size_t, double>> steps;  // t -> (runs, sum)
  for (std::size_t r = 0; r < values.size(); ++r) {
    const std::vector<double>& v = *values[r];
    if (v.empty()) continue;
    double run_sum = 0;
    for (double x : v) run_sum += x;
    sum += run_sum / static_cast<double>(v.size());
    ++a.runs;
    std::map<TimestampNs, bool> seen;  // one value per run and step
    for (std::size_t k = 0; k < v.size(); ++k) {
      const TimestampNs t = (*times[r])[k];
      if (seen.emplace(t, true).second) {
        auto& s = steps[t];
        ++s.first;
        s.second += v[k];
      }
    }
  }
  if (a.runs == 0) {
    a.anees = a.fraction_steps_in_band = kNaN;
    return a;
  }
  a.anees = sum / static_cast<double>(a.runs);
  a.band = average_nees_band(a.runs, dof);
  a.in_band = a.band.contains(a.anees);
  std::size_t inside = 0;
  for (const auto& [t, s] : steps) {
    if (s.first != a.runs) continue;
    ++a.common_steps;
    if (a.band.contains(s.second / static_cast<double>(a.runs))) ++inside;
  }
  a.fraction_steps_in_band =
      a.common_steps ? static_cast<double>(inside) / static_cast<double>(a.common_steps) : kNaN;
  return a;
}

const MeanMetric* find_mean(const ScenarioAggregate& agg, const std::string& name) {
  for (const MeanMetric& m : agg.means)
    if (m.name == name) return &m;
  return nullptr;
}

void threshold_target(ScenarioAggregate& agg, const std::string& name, const std::string& metric,
                      std::optional<double> limit, bool at_most) {
  if (!limit) return;
  TargetResult t;
  t.name = name;
  t.requirement = fmt::format("{} {} {}", metric, at_most ? "<=" : ">=", *limit);
  if (const MeanMetric* m = find_mean(agg, metric)) {
    t.evaluated = true;
    t.value = m->mean;
    t.pass = at_most ? m->mean <= *limit : m->mean >= *limit;
  } else {
    t.value = kNaN;
  }
  agg.targets.push_back(t);
}

/// The session's drawn device, or null when it has none. Throws InputError when the file
/// is there but is not JSON.
nlohmann::json read_device(const fs::path& session) {
  const fs::path file = session / "state_groundtruth_estimate0" / "device.json";
  std::ifstream in(file, std::ios::binary);
  if (!in) return nullptr;
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(file, std::string("not JSON: ") + e.what());
  }
}

}  // namespace

std::vector<std::uint64_t> parse_seeds(const std::string& text) {
  std::vector<std::uint64_t> seeds;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = text.find(',', start);
    const std::string part =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const std::size_t dash = part.find('-');
    if (dash == std::string::npos) {
      seeds.push_back(parse_u64(part, text));
    } else {
      const std::uint64_t a = parse_u64(part.substr(0, dash), text);
      const std::uint64_t b = parse_u64(part.substr(dash + 1), text);
      if (b < a) throw std::invalid_argument("seeds '" + text + "': range '" + part + "' is empty");
      if (b - a >= 100000)
        throw std::invalid_argument("seeds '" + text + "': range '" + part + "' is too long");
      for (std::uint64_t s = a; s <= b; ++s) seeds.push_back(s);
    }
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return seeds;
}

bool BatchReport::all_runs_ok() const {
  for (const RunRecord& r : runs)
    if (!r.ok) return false;
  return true;
}

bool BatchReport::all_targets_pass() const {
  for (const ScenarioAggregate& s : scenarios)
    for (const TargetResult& t : s.targets)
      if (t.evaluated && !t.pass) return false;
  return true;
}

ScenarioAggregate aggregate_scenario(const std::string& scenario,
                                     const std::vector<RunRecord>& runs,
                                     const Thresholds& thresholds) {
  return aggregate_scenario(scenario, "", runs, thresholds);
}

ScenarioAggregate aggregate_scenario(const std::string& scenario, const std::string& profile,
                                     const std::vector<RunRecord>& runs,
                                     const Thresholds& thresholds) {
  ScenarioAggregate agg;
  agg.scenario = scenario;
  agg.profile = profile;
  std::vector<const RunReport*> reports;
  for (const RunRecord& r : runs) {
    if (r.scenario != scenario || r.profile != profile) continue;
    ++agg.runs;
    if (r.ok && r.report) {
      ++agg.runs_ok;
      reports.push_back(&*r.report);
    }
  }

  // Mean metrics over the runs.
  for (const char* traj : {"filter", "camera", "camera_live", "keyframes", "gnss"}) {
    std::map<std::string, std::vector<double>> v;
    std::vector<std::string> order;
    auto put = [&](const std::string& key, double x) {
      if (!v.count(key)) order.push_back(key);
      v[key].push_back(x);
    };
    for (const RunReport* rep : reports) {
      const TrajectoryReport* t = rep->trajectory(traj);
      if (!t || !t->error.empty()) continue;
      put("ate.position.rmse_m", t->ate.position.rmse);
      put("ate.horizontal.rmse_m", t->ate.horizontal.rmse);
      put("ate.vertical.rmse_m", t->ate.vertical.rmse);
      put("ate.position.max_m", t->ate.position.max);
      if (t->oriented) {
        put("rotation.rmse_deg", t->ate.rotation.rmse);
        put("tilt.rmse_deg", t->ate.tilt.rmse);
        put("yaw.rmse_deg", t->ate.yaw.rmse);
        put("roll.rmse_deg", t->ate.roll.rmse);
        put("pitch.rmse_deg", t->ate.pitch.rmse);
      }
      for (const RpeWindow& w : t->rpe) {
        put(fmt::format("rpe.{}m.translation_pct.mean", w.distance_m), w.translation_pct.mean);
        if (t->oriented)
          put(fmt::format("rpe.{}m.rotation_deg_per_100m.mean", w.distance_m),
              w.rotation_deg_per_100m.mean);
      }
    }
    for (const std::string& key : order) add_mean(agg.means, std::string(traj) + "." + key, v[key]);
  }
  {
    AteRatio& q = agg.ate_ratio;
    double sum = 0;
    q.max = kNaN;
    for (const RunReport* rep : reports) {
      const TrajectoryReport* f = rep->trajectory("filter");
      const TrajectoryReport* g = rep->trajectory("gnss");
      if (!f || !g || !f->error.empty() || !g->error.empty()) continue;
      const double ratio = f->ate.position.rmse / g->ate.position.rmse;
      if (!std::isfinite(ratio)) continue;
      ++q.runs;
      sum += ratio;
      q.max = q.runs == 1 ? ratio : std::max(q.max, ratio);
      if (ratio > 1.0) ++q.worse_than_gnss;
    }
    q.mean = q.runs ? sum / static_cast<double>(q.runs) : kNaN;
  }
  {
    std::vector<double> rtf, wall;
    for (const RunReport* rep : reports)
      if (rep->runtime) {
        rtf.push_back(rep->runtime->real_time_factor.value_or(kNaN));
        wall.push_back(rep->runtime->wall_time_s.value_or(kNaN));
      }
    add_mean(agg.means, "runtime.real_time_factor", rtf);
    add_mean(agg.means, "runtime.wall_time_s", wall);
  }

  // Monte-Carlo NEES.
  std::vector<const NeesReport*> nees;
  for (const RunReport* rep : reports)
    if (rep->nees) nees.push_back(&*rep->nees);
  const struct {
    const char* name;
    std::size_t dof;
  } kinds[] = {{"position", 3}, {"orientation", 3}, {"pose", 6}, {"full", 15}};
  for (const auto& kind : kinds) {
    std::vector<const std::vector<TimestampNs>*> times;
    std::vector<const std::vector<double>*> values;
    for (const NeesReport* n : nees) {
      const std::string k = kind.name;
      times.push_back(k == "full" ? &n->full_t_ns : &n->t_ns);
      values.push_back(k == "position"      ? &n->position_values
                       : k == "orientation" ? &n->orientation_values
                       : k == "pose"        ? &n->pose_values
                                            : &n->full_values);
    }
    agg.nees_names.push_back(kind.name);
    agg.nees.push_back(average_nees(kind.dof, times, values));
  }
  const double c95 = fusion::chi_square_quantile(0.95, 3);
  std::size_t covered = 0;
  for (const NeesReport* n : nees)
    for (double x : n->position_values) {
      ++agg.coverage_rows;
      if (x < c95) ++covered;
    }
  agg.coverage95 = agg.coverage_rows
                       ? static_cast<double>(covered) / static_cast<double>(agg.coverage_rows)
                       : kNaN;

  // Targets. NEES of "the state": all 15 dimensions when every run has them, else the
  // 6-dof pose the filter reports.
  {
    const AverageNees& full = agg.nees[3];
    const AverageNees& pose = agg.nees[2];
    const bool use_full = full.runs > 0 && full.runs == nees.size();
    const AverageNees& a = use_full ? full : pose;
    TargetResult t;
    t.name = fmt::format("nees_{}dof_in_95_band", a.dof);
    t.evaluated = a.runs > 0;
    t.value = a.anees;
    t.requirement = t.evaluated ? fmt::format("ANEES over {} runs in [{:.4f}, {:.4f}]", a.runs,
                                              a.band.lower, a.band.upper)
                                : "ANEES in the 95% chi-square band (no filter_cov.csv)";
    t.pass = t.evaluated && a.in_band;
    agg.targets.push_back(t);
  }
  {
    TargetResult t;
    t.name = "position_coverage95";
    t.requirement = fmt::format("fraction of rows with position NEES < {:.3f} >= 0.95", c95);
    t.evaluated = agg.coverage_rows > 0;
    t.value = agg.coverage95;
    t.pass = t.evaluated && agg.coverage95 >= 0.95;
    agg.targets.push_back(t);
  }
  threshold_target(agg, "filter_ate", "filter.ate.position.rmse_m", thresholds.max_ate_m, true);
  threshold_target(agg, "filter_tilt", "filter.tilt.rmse_deg", thresholds.max_tilt_deg, true);
  threshold_target(agg, "filter_yaw", "filter.yaw.rmse_deg", thresholds.max_yaw_deg, true);
  threshold_target(agg, "real_time_factor", "runtime.real_time_factor",
                   thresholds.min_real_time_factor, false);
  return agg;
}

BatchReport run_batch(const BatchOptions& options) {
  BatchReport report;
  report.options = options;
  fs::create_directories(options.work_dir);
  const std::vector<std::string> profiles =
      options.profiles.empty() ? std::vector<std::string>{""} : options.profiles;
  const std::size_t runs = options.scenarios.size() * profiles.size() * options.seeds.size();
  std::size_t run = 0;
  for (const std::string& scenario : options.scenarios) {
    for (const std::string& profile : profiles) {
      for (std::uint64_t seed : options.seeds) {
        const auto step = [&](const char* what) {
          if (options.on_step) options.on_step({run, runs, scenario, seed, what});
        };
        RunRecord rec;
        rec.scenario = scenario;
        rec.profile = profile;
        rec.seed = seed;
        const std::string name = profile.empty() ? fmt::format("{}-{}", scenario, seed)
                                                 : fmt::format("{}-{}-{}", scenario, profile, seed);
        rec.session = options.work_dir / name;
        rec.result_dir = rec.session / "out";
        const fs::path log = options.work_dir / (name + ".log");
        try {
          fs::remove_all(rec.session);
          fs::remove(log);
          std::vector<std::string> sim = {options.executable.string(),
                                          "simulate",
                                          "--out",
                                          rec.session.string(),
                                          "--scenario",
                                          scenario,
                                          "--seed",
                                          std::to_string(seed)};
          if (!profile.empty()) {
            sim.push_back("--profile");
            sim.push_back(profile);
          }
          if (options.no_camera) sim.push_back("--no-camera");
          if (options.duration_s) {
            sim.push_back("--duration");
            sim.push_back(fmt::format("{}", *options.duration_s));
          }
          std::vector<std::string> rep = {options.executable.string(), "replay",
                                          rec.session.string(), "--out", rec.result_dir.string()};
          if (options.no_slam) rep.push_back("--no-slam");
          if (!options.config.empty()) {
            rep.push_back("--config");
            rep.push_back(fs::absolute(options.config).string());
          }
          if (options.pose_rate_hz > 0) {
            rep.push_back("--pose-rate");
            rep.push_back(fmt::format("{}", options.pose_rate_hz));
          }
          bool ok = true;
          for (const auto* argv : {&sim, &rep}) {
            step(argv == &sim ? "simulate" : "replay");
            const int rc = run_child(*argv, log, ChildLog::kAppend);
            if (rc != 0) {
              rec.error = fmt::format("'{}' exited with status {} (output in {})", join(*argv), rc,
                                      log.string());
              ok = false;
              break;
            }
          }
          if (ok) {
            step("evaluate");
            rec.report = evaluate_run(rec.session, rec.result_dir, options.evaluate);
            rec.device = read_device(rec.session);
            rec.ok = true;
          }
        } catch (const std::exception& e) {
          rec.error = e.what();
        }
        if (options.progress && !rec.ok)
          *options.progress << "bench: run failed: " << rec.error << '\n';
        report.runs.push_back(std::move(rec));
        ++run;
      }
    }
  }
  for (const std::string& scenario : options.scenarios)
    for (const std::string& profile : profiles)
      report.scenarios.push_back(
          aggregate_scenario(scenario, profile, report.runs, options.thresholds));
  return report;
}

}  // namespace geoposed::bench
