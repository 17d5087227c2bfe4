#include "geoposed/bench/plots.hpp"

#include <unistd.h>

#include <fmt/format.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "geoposed/bench/nees_band.hpp"
#include "geoposed/bench/result_files.hpp"
#include "geoposed/core/error.hpp"
#include "geoposed/core/session.hpp"
#include "geoposed/core/session_reader.hpp"
#include "child_process.hpp"
#include "plot_script.hpp"

namespace geoposed::bench {
namespace {

namespace fs = std::filesystem;
using nlohmann::ordered_json;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string g(double x) { return std::isfinite(x) ? fmt::format("{:.9g}", x) : "nan"; }
double secs(TimestampNs t, TimestampNs t0) { return static_cast<double>(t - t0) * 1e-9; }

/// A CSV file: "# a,b,c" then rows; checked for write errors when closed.
class Csv {
 public:
  Csv(const fs::path& file, const std::string& header) : file_(file), out_(file, std::ios::binary) {
    if (!out_) throw InputError(file, "cannot write");
    out_ << "# " << header << '\n';
  }
  void row(const std::vector<double>& v) {
    for (std::size_t i = 0; i < v.size(); ++i) out_ << (i ? "," : "") << g(v[i]);
    out_ << '\n';
  }
  ~Csv() noexcept(false) {
    out_.close();
    if (!out_ && std::uncaught_exceptions() == 0) throw InputError(file_, "write failed");
  }

 private:
  fs::path file_;
  std::ofstream out_;
};

void write_text(const fs::path& file, std::string_view text) {
  std::ofstream out(file, std::ios::binary);
  out << text;
  if (!out) throw InputError(file, "cannot write");
}

void prepare(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw InputError(dir, "cannot create: " + ec.message());
  write_text(dir / "plot_bench.py", kPlotScript);
}

const char* const kTrajectoryHeader = "t,x,y,z,ex,ey,ez,rot_deg,dthx,dthy,dthz";

}  // namespace

void write_plot_data(const PairsReport& r, const fs::path& dir) {
  prepare(dir);
  const TimestampNs t0 = r.t_ns.empty() ? 0 : r.t_ns.front();
  {
    Csv ref(dir / "reference.csv", kTrajectoryHeader);
    Csv est(dir / "estimate.csv", kTrajectoryHeader);
    for (std::size_t k = 0; k < r.t_ns.size(); ++k) {
      const double t = secs(r.t_ns[k], t0);
      const Pose& Q = r.T_ref[k];
      const Pose& P = r.T_est[k];
      const Eigen::Vector3d e = Q.p - P.p;
      // dtheta of q_ref = q_est Exp(dtheta), in the estimate's frame
      const Eigen::AngleAxisd aa((P.q.conjugate() * Q.q).normalized());
      Eigen::Vector3d dth = aa.angle() * aa.axis();
      if (aa.angle() > M_PI) dth = (aa.angle() - 2 * M_PI) * aa.axis();
      ref.row({t, Q.p.x(), Q.p.y(), Q.p.z(), 0, 0, 0, 0, 0, 0, 0});
      est.row({t, P.p.x(), P.p.y(), P.p.z(), e.x(), e.y(), e.z(), r.rotation_error_deg[k], dth.x(),
               dth.y(), dth.z()});
    }
  }
  ordered_json meta = {{"kind", "pairs"},
                       {"title", r.estimate_file.filename().string() + " vs " +
                                     r.reference_file.filename().string()},
                       {"align", to_string(r.alignment.method)},
                       {"top_view", {"reference", "estimate"}},
                       {"errors", {"estimate"}},
                       {"oriented", {"estimate"}},
                       {"sigma", false},
                       {"nees", false}};
  write_text(dir / "plot.json", meta.dump(2) + "\n");
}

void write_plot_data(const RunReport& r, const fs::path& dir) {
  prepare(dir);
  const SessionLayout layout = open_session(r.session);
  const std::vector<GroundTruthState> truth = read_ground_truth(layout);
  const TimestampNs t0 = truth.empty() ? 0 : truth.front().t_ns;
  {
    Csv c(dir / "truth.csv", "t,x,y,z");
    const std::size_t step = std::max<std::size_t>(1, truth.size() / 20000);
    for (std::size_t k = 0; k < truth.size(); k += step)
      c.row({secs(truth[k].t_ns, t0), truth[k].p_WB.x(), truth[k].p_WB.y(),
             truth[k].p_WB.z()});
  }
  ordered_json top = {"truth"}, errors = ordered_json::array(), oriented = ordered_json::array();
  for (const TrajectoryReport& t : r.trajectories) {
    Csv c(dir / (t.name + ".csv"), kTrajectoryHeader);
    const ErrorSeries& s = t.series;
    for (std::size_t k = 0; k < s.t_ns.size(); ++k) {
      const bool o = k < s.dtheta.size();
      c.row({secs(s.t_ns[k], t0), s.p_est[k].x(), s.p_est[k].y(), s.p_est[k].z(), s.e_p[k].x(),
             s.e_p[k].y(), s.e_p[k].z(), o ? s.rotation_deg[k] : kNaN, o ? s.dtheta[k].x() : kNaN,
             o ? s.dtheta[k].y() : kNaN, o ? s.dtheta[k].z() : kNaN});
    }
    if (t.name != "camera_live") top.push_back(t.name);
    if (t.name == "filter" || t.name == "camera" || t.name == "gnss") errors.push_back(t.name);
    if (t.oriented && (t.name == "filter" || t.name == "camera")) oriented.push_back(t.name);
  }
  bool sigma = false;
  const fs::path cov_file = r.result_dir / "filter_cov.csv";
  if (fs::exists(cov_file) && r.trajectory("filter")) {
    Csv c(dir / "filter_sigma.csv", "t,sx,sy,sz,sthx,sthy,sthz");
    for (const CovarianceRow& row : read_filter_cov(cov_file)) {
      std::vector<double> v = {secs(row.t_ns, t0)};
      for (int i = 0; i < 6; ++i) v.push_back(std::sqrt(std::max(0.0, row.P(i, i))));
      c.row(v);
    }
    sigma = true;
  }
  const bool nees = r.nees && !r.nees->t_ns.empty();
  if (nees) {
    Csv c(dir / "nees.csv", "t,position,orientation,pose");
    const NeesReport& n = *r.nees;
    for (std::size_t k = 0; k < n.t_ns.size(); ++k)
      c.row({secs(n.t_ns[k], t0), n.position_values[k], n.orientation_values[k],
             n.pose_values[k]});
  }
  const Band b3 = average_nees_band(1, 3), b6 = average_nees_band(1, 6);
  ordered_json meta = {{"kind", "run"},
                       {"title", r.result_dir.filename().string()},
                       {"align", to_string(r.options.alignment)},
                       {"top_view", top},
                       {"errors", errors},
                       {"oriented", oriented},
                       {"sigma", sigma && r.options.alignment == AlignmentMethod::kNone},
                       {"nees", nees},
                       {"bands", {{"3", {b3.lower, b3.upper}}, {"6", {b6.lower, b6.upper}}}}};
  write_text(dir / "plot.json", meta.dump(2) + "\n");
}

void write_plot_data(const BatchReport& b, const fs::path& dir) {
  prepare(dir);
  ordered_json labels = ordered_json::array();
  {
    Csv c(dir / "seeds.csv", "filter_ate_m,gnss_ate_m,tilt_deg,yaw_deg,camera_ate_m");
    for (const RunRecord& run : b.runs) {
      double ate = kNaN, gnss = kNaN, tilt = kNaN, yaw = kNaN, cam = kNaN;
      if (run.report) {
        if (const TrajectoryReport* t = run.report->trajectory("filter"); t && t->error.empty()) {
          ate = t->ate.position.rmse;
          tilt = t->ate.tilt.rmse;
          yaw = t->ate.yaw.rmse;
        }
        if (const TrajectoryReport* t = run.report->trajectory("gnss"); t && t->error.empty())
          gnss = t->ate.position.rmse;
        if (const TrajectoryReport* t = run.report->trajectory("camera"); t && t->error.empty())
          cam = t->ate.position.rmse;
      }
      c.row({ate, gnss, tilt, yaw, cam});
      labels.push_back(run.scenario + (run.profile.empty() ? "" : "/" + run.profile) + "/" +
                       std::to_string(run.seed));
    }
  }
  ordered_json meta = {{"kind", "batch"}, {"run_labels", labels}};
  write_text(dir / "plot.json", meta.dump(2) + "\n");
}

fs::path plot_python() {
  const char* env = std::getenv("GEOPOSED_PYTHON");
  return env && *env ? fs::path(env) : fs::path("/usr/bin/python3");
}

PlotOutcome render_plots(const fs::path& dir, const fs::path& python) {
  PlotOutcome out;
  const fs::path log = dir / "plot.log";
  if (::access(python.c_str(), X_OK) != 0) {
    out.message = fmt::format("no plots: {} is not there (Debian: apt-get install python3 "
                              "python3-matplotlib python3-numpy); the numeric report is complete",
                              python.string());
    return out;
  }
  const std::vector<std::string> argv = {python.string(), (dir / "plot_bench.py").string(),
                                         dir.string()};
  int code = 0;
  try {
    code = run_child(argv, log, ChildLog::kTruncate);
  } catch (const std::runtime_error& e) {
    out.message = fmt::format("no plots: {}", e.what());
    return out;
  }
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  if (code == 3) {
    out.message = fmt::format("no plots: {} has no matplotlib/numpy (Debian: apt-get install "
                              "python3-matplotlib python3-numpy); the numeric report is complete",
                              python.string());
    return out;
  }
  if (code != 0) {
    out.message = fmt::format("no plots: {} failed (exit {}); its output is in {}", argv[1], code,
                              log.string());
    return out;
  }
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line))
    if (line.size() > 4 && line.compare(line.size() - 4, 4, ".png") == 0) out.pngs.push_back(line);
  out.ok = true;
  return out;
}

}  // namespace geoposed::bench
