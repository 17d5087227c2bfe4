#include "geoposed/bench/evaluate.hpp"

#include <fmt/format.h>
#include <numbers>

#include <algorithm>
#include <map>

#include "geoposed/bench/result_files.hpp"
#include "geoposed/core/error.hpp"
#include "geoposed/core/session.hpp"
#include "geoposed/core/session_reader.hpp"
#include "geoposed/core/tum.hpp"

namespace geoposed::bench {

const TrajectoryReport* RunReport::trajectory(const std::string& name) const {
  for (const TrajectoryReport& t : trajectories)
    if (t.name == name) return &t;
  return nullptr;
}

namespace {

namespace fs = std::filesystem;

struct TrajectorySpec {
  const char* name;
  const char* file;
  const char* frame;
  bool oriented;
  bool optional = false;  ///< not listed as absent (camera_live.tum exists only with SLAM)
};
constexpr TrajectorySpec kTrajectories[] = {
    {"filter", "filter.tum", "B", true},
    {"camera", "camera.tum", "C", true},
    {"camera_live", "camera_live.tum", "C", true, true},
    {"keyframes", "keyframes.tum", "C", true},
    {"gnss", "gnss.tum", "A", false},
    // geoposed refine's output directory (docs/refine.md).
    {"reference", "reference.tum", "C", true, true},
};

std::vector<Eigen::Vector3d> positions(const std::vector<AssociatedPair>& pairs, bool est) {
  std::vector<Eigen::Vector3d> v;
  v.reserve(pairs.size());
  for (const AssociatedPair& p : pairs) v.push_back(est ? p.T_W_X_est.p : p.T_W_X_true.p);
  return v;
}

NeesReport compute_nees(const Association& filter, const std::vector<CovarianceRow>& cov,
                        const std::vector<FilterStateRow>* states, bool truth_full,
                        std::string full_reason) {
  NeesReport r;
  r.cov_rows = cov.size();
  std::map<TimestampNs, std::size_t> cov_at, state_at;
  for (std::size_t i = 0; i < cov.size(); ++i) cov_at.emplace(cov[i].t_ns, i);
  if (states)
    for (std::size_t i = 0; i < states->size(); ++i) state_at.emplace((*states)[i].t_ns, i);
  r.full_available = states && truth_full;
  r.full_unavailable_reason = r.full_available ? "" : std::move(full_reason);
  for (const AssociatedPair& p : filter.pairs) {
    const auto c = cov_at.find(p.t_ns);
    if (c == cov_at.end()) {
      ++r.without_covariance;
      continue;
    }
    const Eigen::Matrix<double, 15, 15>& P = cov[c->second].P;
    const Eigen::Matrix<double, 6, 1> e = pose_error(p.T_W_X_true, p.T_W_X_est);
    const auto n_pos = nees(e.head<3>(), P.topLeftCorner<3, 3>());
    const auto n_rot = nees(e.tail<3>(), P.block<3, 3>(3, 3));
    const auto n_pose = nees(e, P.topLeftCorner<6, 6>());
    if (!n_pos || !n_rot || !n_pose) {
      ++r.not_positive_definite;
      continue;
    }
    ++r.evaluated;
    r.t_ns.push_back(p.t_ns);
    r.position_values.push_back(*n_pos);
    r.orientation_values.push_back(*n_rot);
    r.pose_values.push_back(*n_pose);
    if (!r.full_available) continue;
    const auto s = state_at.find(p.t_ns);
    if (s == state_at.end() || !p.truth.v_WB || !p.truth.b_g || !p.truth.b_a) continue;
    const FilterStateRow& x = (*states)[s->second];
    Eigen::Matrix<double, 15, 1> e15;
    e15.head<6>() = e;
    e15.segment<3>(6) = *p.truth.v_WB - x.v_WB;
    e15.segment<3>(9) = *p.truth.b_g - x.b_g;
    e15.segment<3>(12) = *p.truth.b_a - x.b_a;
    if (const auto n_full = nees(e15, P)) {
      r.full_t_ns.push_back(p.t_ns);
      r.full_values.push_back(*n_full);
    }
  }
  r.position = nees_stats(r.position_values, 3);
  r.orientation = nees_stats(r.orientation_values, 3);
  r.pose = nees_stats(r.pose_values, 6);
  r.full = nees_stats(r.full_values, 15);
  return r;
}

std::optional<double> number_field(const nlohmann::json& j, const char* key,
                                   std::vector<std::string>& notes) {
  const auto it = j.find(key);
  if (it == j.end()) {
    notes.push_back(fmt::format("summary.json has no \"{}\"", key));
    return std::nullopt;
  }
  if (!it->is_number()) {
    notes.push_back(fmt::format("summary.json: \"{}\" is not a number", key));
    return std::nullopt;
  }
  return it->get<double>();
}

}  // namespace

RunReport evaluate_run(const fs::path& session_dir, const fs::path& result_dir,
                       const EvaluateOptions& options) {
  RunReport report;
  report.session = session_dir;
  report.result_dir = result_dir;
  report.options = options;

  const SessionLayout layout = open_session(session_dir);
  if (!layout.has(StreamId::kGroundTruth))
    throw InputError(session_dir,
                     "session has no ground truth (state_groundtruth_estimate0/data.csv)");
  if (!fs::is_directory(result_dir))
    throw InputError(result_dir, "result directory does not exist");
  std::vector<SkippedRow> skipped;
  std::vector<GroundTruthState> truth_states = read_ground_truth(layout, &skipped);
  report.truth_rows = truth_states.size();
  report.truth_skipped = skipped.size();
  for (const SkippedRow& s : skipped)
    report.notes.push_back(fmt::format("{}:{}: ground truth row skipped: {} ({})", s.file.string(),
                                       s.line, s.reason, s.detail));
  if (truth_states.empty())
    throw InputError(layout.data_file(StreamId::kGroundTruth), "ground truth has no usable rows");
  report.truth_has_velocity = true;
  report.truth_has_biases = true;
  for (const GroundTruthState& s : truth_states) {
    report.truth_has_velocity = report.truth_has_velocity && s.v_WB.has_value();
    report.truth_has_biases = report.truth_has_biases && s.b_g.has_value() && s.b_a.has_value();
  }
  const TruthInterpolator truth(std::move(truth_states));
  const SessionCalibration& calib = layout.metadata.calibration;

  std::optional<Association> filter_association;
  for (const TrajectorySpec& spec : kTrajectories) {
    const fs::path file = result_dir / spec.file;
    if (!fs::exists(file)) {
      if (!spec.optional) report.absent.push_back(spec.file);
      continue;
    }
    TrajectoryReport t;
    t.name = spec.name;
    t.file = file;
    t.frame = spec.frame;
    t.oriented = spec.oriented;
    std::vector<StampedPose> poses = read_tum(file);
    t.rows = poses.size();
    const auto by_time = [](const StampedPose& a, const StampedPose& b) { return a.t_ns < b.t_ns; };
    if (!std::is_sorted(poses.begin(), poses.end(), by_time)) {
      // RPE walks the trajectory in time order; the file's order is not trusted.
      std::stable_sort(poses.begin(), poses.end(), by_time);
      report.notes.push_back(fmt::format("{}: rows not in time order; sorted by time", spec.file));
    }

    Pose T_B_X;  // X's pose in the body frame
    AssociationOptions assoc;
    assoc.max_gap_ns = options.max_gap_ns;
    if (std::string(spec.frame) == "C") {
      if (!calib.cam0) {
        t.error = "session has no cam0 calibration (T_cam_imu), so no camera truth";
        report.trajectories.push_back(std::move(t));
        continue;
      }
      T_B_X = Pose::from_isometry(calib.cam0->T_cam_imu).inverse();
      if (options.camera_timeshift)
        assoc.time_offset_ns = from_seconds(calib.cam0->timeshift_cam_imu_s);
    } else if (std::string(spec.frame) == "A") {
      if (calib.gnss0) {
        T_B_X.p = calib.gnss0->p_imu_antenna;
      } else {
        report.notes.push_back(
            "session has no gnss0 calibration: antenna taken at the body origin");
      }
    }
    Association a = associate(poses, truth, T_B_X, assoc);
    t.associated = a.pairs.size();
    t.outside_span = a.outside_span;
    t.gap = a.gap;
    try {
      t.alignment = align(positions(a.pairs, true), positions(a.pairs, false), options.alignment);
      if (t.oriented && t.alignment.degenerate) {
        std::vector<Eigen::Quaterniond> q_est, q_true;
        for (const AssociatedPair& p : a.pairs) {
          q_est.push_back(p.T_W_X_est.q);
          q_true.push_back(p.T_W_X_true.q);
        }
        refit_rotation_from_orientations(t.alignment, positions(a.pairs, true),
                                         positions(a.pairs, false), q_est, q_true);
        if (t.alignment.rotation_from_orientations)
          report.notes.push_back(fmt::format(
              "{}: the positions do not determine the {} rotation (degenerate): it is fitted "
              "to the orientations, so the rotation errors show their spread, not an offset",
              spec.name, to_string(options.alignment)));
      }
      t.ate = compute_ate(a.pairs, t.alignment, t.oriented, T_B_X.inverse());
      t.rpe = compute_rpe(a.pairs, t.alignment, t.oriented, options.rpe_distances_m);
      for (const AssociatedPair& p : a.pairs) {
        const Pose est{t.alignment.apply(p.T_W_X_est.q), t.alignment.apply(p.T_W_X_est.p)};
        t.series.t_ns.push_back(p.t_ns);
        t.series.p_est.push_back(est.p);
        t.series.e_p.push_back(p.T_W_X_true.p - est.p);
        if (!t.oriented) continue;
        t.series.dtheta.push_back(pose_error(p.T_W_X_true, est).tail<3>());
        t.series.rotation_deg.push_back(rotation_error(p.T_W_X_true.q, est.q).angle_rad * 180.0 /
                                        std::numbers::pi);
      }
    } catch (const std::invalid_argument& e) {
      t.error = e.what();
      t.ate = compute_ate({}, Alignment{}, t.oriented);
      t.rpe = compute_rpe({}, Alignment{}, t.oriented, options.rpe_distances_m);
    }
    if (t.name == "filter") filter_association = std::move(a);
    report.trajectories.push_back(std::move(t));
  }

  const fs::path cov_file = result_dir / "filter_cov.csv";
  const fs::path state_file = result_dir / "filter_state.csv";
  const bool has_cov = fs::exists(cov_file);
  const bool has_state = fs::exists(state_file);
  if (!has_cov) report.absent.push_back("filter_cov.csv");
  if (!has_state) report.absent.push_back("filter_state.csv");
  if (has_cov && filter_association) {
    const std::vector<CovarianceRow> cov = read_filter_cov(cov_file);
    std::vector<FilterStateRow> states;
    if (has_state) states = read_filter_state(state_file);
    std::string reason;
    if (!has_state)
      reason = "no filter_state.csv (the filter's velocity and biases)";
    else if (!(report.truth_has_velocity && report.truth_has_biases))
      reason = "ground truth lacks velocity or bias columns";
    report.nees = compute_nees(*filter_association, cov, has_state ? &states : nullptr,
                               report.truth_has_velocity && report.truth_has_biases, reason);
  } else if (has_cov) {
    report.notes.push_back("filter_cov.csv without filter.tum: no NEES");
  }

  const fs::path summary_file = result_dir / "summary.json";
  if (fs::exists(summary_file)) {
    RuntimeReport rt;
    rt.summary = read_summary(summary_file);
    rt.wall_time_s = number_field(rt.summary, "wall_time_s", report.notes);
    rt.session_duration_s = number_field(rt.summary, "session_duration_s", report.notes);
    if (rt.wall_time_s && rt.session_duration_s && *rt.wall_time_s > 0)
      rt.real_time_factor = *rt.session_duration_s / *rt.wall_time_s;
    report.runtime = std::move(rt);
  } else {
    report.absent.push_back("summary.json");
  }
  return report;
}

}  // namespace geoposed::bench
