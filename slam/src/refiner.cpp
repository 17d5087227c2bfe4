#include "geoposed/slam/refiner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>
#include <unordered_map>

#include "geoposed/slam/correlated_prior.hpp"

namespace geoposed::slam {
namespace {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return Eigen::AngleAxisd((a.conjugate() * b).normalized()).angle();
}

/// The optical axis (C's z) in W.
Eigen::Vector3d axis_of(const Pose& T_W_C) { return T_W_C.q * Eigen::Vector3d::UnitZ(); }

/// Union-find over track ids: a loop merges a newer track into an older one.
class TrackRoots {
 public:
  std::uint64_t root(std::uint64_t id) const {
    for (auto it = parent_.find(id); it != parent_.end(); it = parent_.find(id)) id = it->second;
    return id;
  }
  void merge(std::uint64_t from, std::uint64_t into) { parent_[from] = into; }

 private:
  std::unordered_map<std::uint64_t, std::uint64_t> parent_;
};

/// Mutual, ratio-tested Hamming matches between two descriptor sets: (index in a,
/// index in b).
std::vector<std::pair<int, int>> match_descriptors(const std::vector<OrbDescriptor>& a,
                                                   const std::vector<OrbDescriptor>& b,
                                                   const RefinerLoopConfig& c) {
  const auto best_two = [&](const OrbDescriptor& d, const std::vector<OrbDescriptor>& set) {
    int best = -1, d1 = 1 << 30, d2 = 1 << 30;
    for (std::size_t k = 0; k < set.size(); ++k) {
      const int h = hamming_distance(d, set[k]);
      if (h < d1) {
        d2 = d1;
        d1 = h;
        best = static_cast<int>(k);
      } else if (h < d2) {
        d2 = h;
      }
    }
    return std::make_tuple(best, d1, d2);
  };
  std::vector<int> b_best(b.size(), -1);
  for (std::size_t k = 0; k < b.size(); ++k) b_best[k] = std::get<0>(best_two(b[k], a));
  std::vector<std::pair<int, int>> out;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto [j, d1, d2] = best_two(a[i], b);
    if (j < 0 || d1 > c.max_hamming) continue;
    if (d2 < (1 << 30) && !(d1 < c.ratio * d2)) continue;
    if (b_best[static_cast<std::size_t>(j)] != static_cast<int>(i)) continue;
    out.emplace_back(static_cast<int>(i), j);
  }
  return out;
}

}  // namespace

Refiner::Refiner(const CameraCalibration& camera, const Eigen::Vector3d& p_imu_antenna,
                 RefinerConfig config)
    : config_(config), tracker_(CameraModel(camera), config.tracker) {
  const Pose T_C_B = Pose::from_isometry(camera.T_cam_imu);
  p_C_antenna_ = T_C_B * p_imu_antenna;
  focal_px_ = tracker_.camera().focal_px();
}

void Refiner::add_frame(const RefineFrameInput& frame) {
  const auto t0 = Clock::now();
  FrameData f;
  f.t_ns = frame.t_ns;
  f.sequence = frame.sequence;
  f.prior = Pose{frame.prior.q_WX.normalized(), frame.prior.p_WX};
  if (frame.prior.covariance && frame.prior.covariance->allFinite()) {
    f.prior_covariance = *frame.prior.covariance;
  } else {
    f.prior_covariance = Matrix6d::Zero();
    f.prior_covariance.diagonal().head<3>().setConstant(config_.prior_sigma_m * config_.prior_sigma_m);
    f.prior_covariance.diagonal().tail<3>().setConstant(config_.prior_sigma_rad *
                                                        config_.prior_sigma_rad);
  }
  std::optional<Eigen::Matrix3d> R_prev_cur;
  if (last_prior_) R_prev_cur = (last_prior_->q.conjugate() * f.prior.q).normalized().toRotationMatrix();
  last_prior_ = f.prior;
  const TrackedFrame tracked = tracker_.track(frame.t_ns, frame.image, R_prev_cur);
  f.usable = tracked.usable && !tracked.features.empty();
  f.ids.reserve(tracked.features.size());
  f.bearings.reserve(tracked.features.size());
  for (const Feature& feature : tracked.features) {
    f.ids.push_back(feature.id);
    f.bearings.push_back(feature.bearing);
  }
  if (config_.loop.enabled && f.usable && config_.loop.stride_frames > 0 &&
      frames_.size() % static_cast<std::size_t>(config_.loop.stride_frames) == 0)
    f.descriptors = compute_descriptors(frame.image, tracked.features);
  frames_.push_back(std::move(f));
  tracking_s_ += seconds_since(t0);
}

void Refiner::add_gnss(const SlamGnssFix& fix) {
  if (!fix.p_W_antenna.allFinite() || !fix.cov_W.allFinite()) return;
  const auto pos = std::upper_bound(gnss_.begin(), gnss_.end(), fix.t_ns,
                                    [](TimestampNs t, const SlamGnssFix& f) { return t < f.t_ns; });
  gnss_.insert(pos, fix);
}

RefineResult Refiner::solve(const std::function<void(const std::string&)>& on_stage) {
  const auto stage = [&](const char* name) {
    if (on_stage) on_stage(name);
  };
  RefineResult result;
  RefineStats& st = result.stats;
  st.timings.tracking_s = tracking_s_;
  st.frames = frames_.size();
  st.gnss_fixes = gnss_.size();
  for (const FrameData& f : frames_) st.frames_usable += f.usable ? 1 : 0;

  // 1. Tracks (feature id -> (frame, feature index)), triangulated with the priors.
  stage("triangulating tracks");
  Clock::time_point t0;
  std::map<std::uint64_t, std::vector<std::pair<std::size_t, std::size_t>>> tracks;
  for (std::size_t f = 0; f < frames_.size(); ++f)
    for (std::size_t i = 0; i < frames_[f].ids.size(); ++i) tracks[frames_[f].ids[i]].emplace_back(f, i);
  st.tracks = tracks.size();
  // Round 0 triangulates with the filter's poses (whose relative motion is off by
  // decimetres over a second: loose thresholds), registers and adjusts; the last round
  // re-triangulates every track with the adjusted poses (unregistered frames: their
  // prior with the nearest registered frame's correction), tightly, then loops,
  // registration and the final adjustment.
  std::vector<Pose> pose(frames_.size());
  for (std::size_t f = 0; f < frames_.size(); ++f) pose[f] = frames_[f].prior;
  std::map<std::uint64_t, Eigen::Vector3d> points;
  TrackRoots roots;
  RansacConfig ransac;
  ransac.max_iterations = config_.ransac_max_iterations;
  ransac.seed = config_.ransac_seed;
  struct Registered {
    std::size_t frame;
    std::vector<std::pair<std::uint64_t, Eigen::Vector3d>> observations;  // point, bearing
  };
  std::vector<Registered> registered;
  BaProblem problem;
  const int rounds = std::max(1, config_.rounds);
  for (int round = 0; round < rounds; ++round) {
  const bool last = round + 1 == rounds;
  TriangulationConfig triangulation = config_.triangulation;
  triangulation.max_error_rad =
      (last ? config_.triangulation_error_px : config_.initial_triangulation_error_px) / focal_px_;
  ransac.threshold_rad =
      (last ? config_.registration_threshold_px : config_.initial_registration_threshold_px) /
      focal_px_;
  points.clear();
  st.tracks_short = 0;
  st.tracks_rejected.clear();
  t0 = Clock::now();
  for (const auto& [id, obs] : tracks) {
    const std::size_t n = obs.size();
    if (n < static_cast<std::size_t>(std::max(2, config_.min_track_views))) {
      ++st.tracks_short;
      continue;
    }
    const std::size_t m = std::min<std::size_t>(n, std::max(2, config_.max_triangulation_views));
    std::vector<View> views;
    views.reserve(m);
    for (std::size_t k = 0; k < m; ++k) {
      const auto& [f, i] = obs[k * (n - 1) / (m - 1)];
      views.push_back(View{pose[f], frames_[f].bearings[i]});
    }
    const TriangulationResult t = triangulate_checked(views, triangulation);
    if (t.status == TriangulationStatus::kOk)
      points.emplace(id, t.p_W);
    else
      ++st.tracks_rejected[to_string(t.status)];
  }
  st.tracks_triangulated = points.size();
  st.timings.triangulation_s += seconds_since(t0);


  // 2. Loops between descriptor frames: merged tracks.
  t0 = Clock::now();
  if (last && config_.loop.enabled) {
    stage("loop detection");
    const RefinerLoopConfig& lc = config_.loop;
    std::vector<std::size_t> loop_frames;
    for (std::size_t f = 0; f < frames_.size(); ++f)
      if (!frames_[f].descriptors.empty()) loop_frames.push_back(f);
    st.loop_frames = loop_frames.size();
    for (std::size_t li = 0; li < loop_frames.size(); ++li) {
      const FrameData& a = frames_[loop_frames[li]];
      std::set<std::uint64_t> a_roots;
      for (std::uint64_t id : a.ids) a_roots.insert(roots.root(id));
      const double tr_a = a.prior_covariance.topLeftCorner<3, 3>().trace();
      std::vector<std::pair<double, std::size_t>> candidates;
      for (std::size_t lj = 0; lj < li; ++lj) {
        const FrameData& b = frames_[loop_frames[lj]];
        if (a.t_ns - b.t_ns < lc.min_age_ns) continue;
        const double d = (a.prior.p - b.prior.p).norm();
        const double tr_b = b.prior_covariance.topLeftCorner<3, 3>().trace();
        if (d > lc.search_radius_m + lc.search_sigmas * std::sqrt(tr_a + tr_b)) continue;
        if (std::acos(std::clamp(axis_of(a.prior).dot(axis_of(b.prior)), -1.0, 1.0)) >
            lc.max_axis_angle_rad)
          continue;
        const bool connected = std::any_of(b.ids.begin(), b.ids.end(), [&](std::uint64_t id) {
          return a_roots.count(roots.root(id)) > 0;
        });
        if (!connected) candidates.emplace_back(d, loop_frames[lj]);
      }
      std::sort(candidates.begin(), candidates.end());
      if (candidates.size() > static_cast<std::size_t>(lc.max_candidates))
        candidates.resize(static_cast<std::size_t>(lc.max_candidates));
      for (const auto& [distance, fb] : candidates) {
        (void)distance;
        const FrameData& b = frames_[fb];
        ++st.loop_candidates_tried;
        // a's features with descriptors; b's with descriptors and a point.
        std::vector<std::size_t> ia, ib;
        std::vector<OrbDescriptor> da, db;
        for (std::size_t i = 0; i < a.ids.size(); ++i)
          if (const auto d = a.descriptors.find(a.ids[i]); d != a.descriptors.end()) {
            ia.push_back(i);
            da.push_back(d->second);
          }
        for (std::size_t i = 0; i < b.ids.size(); ++i) {
          if (!points.count(roots.root(b.ids[i]))) continue;
          if (const auto d = b.descriptors.find(b.ids[i]); d != b.descriptors.end()) {
            ib.push_back(i);
            db.push_back(d->second);
          }
        }
        const auto matches = match_descriptors(da, db, lc);
        if (static_cast<int>(matches.size()) < lc.min_matches) continue;
        Bearings f_C;
        std::vector<Eigen::Vector3d> p_W;
        for (const auto& [x, y] : matches) {
          f_C.push_back(a.bearings[ia[static_cast<std::size_t>(x)]]);
          p_W.push_back(points.at(roots.root(b.ids[ib[static_cast<std::size_t>(y)]])));
        }
        const AbsolutePoseResult pose = absolute_pose_ransac(f_C, p_W, ransac);
        if (!pose.ok || static_cast<int>(pose.inliers.size()) < lc.min_inliers) continue;
        if ((pose.T_W_C.p - a.prior.p).norm() >
                lc.search_radius_m + lc.search_sigmas * std::sqrt(tr_a) ||
            angle_between(pose.T_W_C.q, a.prior.q) > lc.max_correction_rad)
          continue;
        ++st.loop_verified;
        for (const int k : pose.inliers) {
          const auto& [x, y] = matches[static_cast<std::size_t>(k)];
          const std::uint64_t ra = roots.root(a.ids[ia[static_cast<std::size_t>(x)]]);
          const std::uint64_t rb = roots.root(b.ids[ib[static_cast<std::size_t>(y)]]);
          if (ra == rb) continue;
          // Never two observations of one point in one frame.
          auto& ta = tracks[ra];
          auto& tb = tracks[rb];
          std::set<std::size_t> frames_b;
          for (const auto& o : tb) frames_b.insert(o.first);
          if (std::any_of(ta.begin(), ta.end(), [&](const auto& o) { return frames_b.count(o.first) > 0; }))
            continue;
          tb.insert(tb.end(), ta.begin(), ta.end());
          std::sort(tb.begin(), tb.end());
          ta.clear();
          points.erase(ra);  // the older track's point stays
          roots.merge(ra, rb);
          ++st.loop_tracks_merged;
        }
        break;  // one loop per frame
      }
    }
  }
  st.timings.loops_s += seconds_since(t0);

  // 3. Registration: P3P RANSAC of each frame's points; inlier observations kept.
  stage(last ? "registering frames" : "registering frames (first round)");
  t0 = Clock::now();
  registered.clear();
  st.registration_rejected_inliers = 0;
  st.registration_rejected_gate = 0;
  for (std::size_t f = 0; f < frames_.size(); ++f) {
    const FrameData& fd = frames_[f];
    if (!fd.usable) continue;
    Bearings f_C;
    std::vector<Eigen::Vector3d> p_W;
    std::vector<std::uint64_t> pid;
    std::set<std::uint64_t> seen;
    for (std::size_t i = 0; i < fd.ids.size(); ++i) {
      const std::uint64_t r = roots.root(fd.ids[i]);
      const auto p = points.find(r);
      if (p == points.end() || !seen.insert(r).second) continue;
      f_C.push_back(fd.bearings[i]);
      p_W.push_back(p->second);
      pid.push_back(r);
    }
    if (static_cast<int>(f_C.size()) < config_.min_registration_inliers) {
      ++st.registration_rejected_inliers;
      continue;
    }
    const AbsolutePoseResult pose = absolute_pose_ransac(f_C, p_W, ransac);
    if (!pose.ok || static_cast<int>(pose.inliers.size()) < config_.min_registration_inliers) {
      ++st.registration_rejected_inliers;
      continue;
    }
    const Matrix6d& c = fd.prior_covariance;
    const double max_dp =
        config_.gate_sigmas * std::sqrt(c.topLeftCorner<3, 3>().trace()) + config_.gate_margin_m;
    const double max_dtheta = config_.gate_sigmas * std::sqrt(c.bottomRightCorner<3, 3>().trace()) +
                              config_.gate_margin_rad;
    if ((pose.T_W_C.p - fd.prior.p).norm() > max_dp ||
        angle_between(pose.T_W_C.q, fd.prior.q) > max_dtheta) {
      ++st.registration_rejected_gate;
      continue;
    }
    Registered reg{f, {}};
    for (const int k : pose.inliers)
      reg.observations.emplace_back(pid[static_cast<std::size_t>(k)], f_C[static_cast<std::size_t>(k)]);
    registered.push_back(std::move(reg));
  }
  st.timings.registration_s += seconds_since(t0);

  // 4. The bundle adjustment: keyframe id = frame index, point id = root track id.
  stage(last ? "bundle adjustment" : "bundle adjustment (first round)");
  t0 = Clock::now();
  std::map<std::uint64_t, int> views;
  for (const Registered& r : registered)
    for (const auto& o : r.observations)
      if (o.second.z() > 1e-3) ++views[o.first];
  problem = BaProblem{};
  // The chain of frames the priors join: every frame (an unregistered one has no
  // observations; its priors carry the track across a gap frame by frame, as stiffly as
  // the filter's motion is known, instead of one weak prior over the whole gap), or
  // the registered ones only.
  std::vector<std::size_t> chain;
  {
    std::set<std::size_t> in;
    for (const Registered& r : registered) in.insert(r.frame);
    for (std::size_t f = 0; f < frames_.size(); ++f)
      if (config_.chain_unregistered_frames || in.count(f)) chain.push_back(f);
  }
  for (const std::size_t f : chain)
    problem.keyframes.push_back(BaKeyframe{.id = f, .T_W_C = pose[f], .fixed = false});
  for (const auto& [id, n] : views)
    if (n >= 2) problem.points.push_back(BaPoint{.id = id, .p_W = points.at(id), .fixed = false});
  const double sigma = config_.pixel_sigma / focal_px_;
  for (const Registered& r : registered)
    for (const auto& [id, f] : r.observations)
      if (f.z() > 1e-3 && views[id] >= 2)
        problem.observations.push_back(BaObservation{
            .keyframe_id = r.frame, .point_id = id, .xy = f.head<2>() / f.z(), .sigma = sigma});
  // Priors: the filter's pose (de-weighted) and motion.
  for (std::size_t k = 0; k < chain.size(); ++k) {
    const FrameData& fd = frames_[chain[k]];
    const bool first = k == 0;
    const double dt =
        first ? 1.0 : std::max(to_seconds(fd.t_ns - frames_[chain[k - 1]].t_ns), 1e-3);
    const PriorDeweighting w{
        .position = first ? 1.0 : correlation_factor(config_.pose_prior_position_correlation_s, dt),
        .tilt = correlation_factor(config_.pose_prior_tilt_correlation_s, dt),
        .yaw = correlation_factor(config_.pose_prior_yaw_correlation_s, dt)};
    problem.pose_priors.push_back(BaPosePrior{
        .keyframe_id = chain[k],
        .T_W_C = fd.prior,
        .covariance = deweighted_prior_covariance(fd.prior_covariance, fd.prior.q, w)});
    if (first) continue;
    const FrameData& pa = frames_[chain[k - 1]];
    const double sp = config_.relative_sigma_m_floor + config_.relative_sigma_m_per_s * dt;
    const double sr = config_.relative_sigma_rad_floor + config_.relative_sigma_rad_per_s * dt;
    Matrix6d c = Matrix6d::Zero();
    c.diagonal().head<3>().setConstant(sp * sp);
    c.diagonal().tail<3>().setConstant(sr * sr);
    problem.relative_poses.push_back(BaRelativePose{.keyframe_a = chain[k - 1],
                                                    .keyframe_b = chain[k],
                                                    .T_Ca_Cb = pa.prior.inverse() * fd.prior,
                                                    .covariance = c});
  }
  st.pose_priors = problem.pose_priors.size();
  st.relative_priors = problem.relative_poses.size();
  // GNSS: each fix anchors the nearest registered frame within the window (one fix per
  // frame: the nearest).
  std::map<std::uint64_t, const SlamGnssFix*> anchor_of;
  for (const SlamGnssFix& fix : gnss_) {
    const auto it = std::lower_bound(chain.begin(), chain.end(), fix.t_ns,
                                     [&](std::size_t f, TimestampNs t) { return frames_[f].t_ns < t; });
    std::optional<std::size_t> best;
    for (auto c = it == chain.begin() ? it : std::prev(it); c != chain.end() && c <= it; ++c) {
      const DurationNs dt = std::abs(frames_[*c].t_ns - fix.t_ns);
      if (dt <= config_.gnss_anchor_max_dt_ns &&
          (!best || dt < std::abs(frames_[*best].t_ns - fix.t_ns)))
        best = *c;
    }
    if (!best) continue;
    auto& slot = anchor_of[*best];
    if (!slot || std::abs(fix.t_ns - frames_[*best].t_ns) < std::abs(slot->t_ns - frames_[*best].t_ns))
      slot = &fix;
  }
  const double w2 = config_.gnss_white_share * config_.gnss_white_share;
  std::optional<std::uint64_t> previous_bias;
  for (const auto& [frame, fix] : anchor_of) {
    BaGnssAnchor anchor{.keyframe_id = frame,
                        .p_W_antenna = fix->p_W_antenna,
                        .p_C_antenna = p_C_antenna_,
                        .cov_W = fix->cov_W,
                        .bias_id = std::nullopt};
    if (config_.gnss_bias) {
      anchor.cov_W = w2 * fix->cov_W;
      anchor.bias_id = frame;
      problem.gnss_biases.push_back(BaGnssBias{.id = frame, .b_W = Eigen::Vector3d::Zero(), .fixed = false});
      const Eigen::Matrix3d Sigma_b = (1.0 - w2) * fix->cov_W;
      if (previous_bias) {
        const double phi = std::exp(-std::abs(to_seconds(frames_[frame].t_ns - frames_[*previous_bias].t_ns)) /
                                    config_.gnss_bias_tau_s);
        problem.gnss_bias_links.push_back(BaGnssBiasLink{
            .bias_a = *previous_bias, .bias_b = frame, .phi = phi, .covariance = (1.0 - phi * phi) * Sigma_b});
      } else {
        problem.gnss_bias_priors.push_back(
            BaGnssBiasPrior{.bias_id = frame, .b_prior_W = Eigen::Vector3d::Zero(), .covariance = Sigma_b});
      }
      previous_bias = frame;
    }
    problem.gnss_anchors.push_back(anchor);
  }
  st.gnss_anchors = problem.gnss_anchors.size();
  const auto gnss_rms = [&](bool white, double& h, double& v) {
    std::map<std::uint64_t, const BaGnssBias*> bias;
    for (const BaGnssBias& b : problem.gnss_biases) bias.emplace(b.id, &b);
    std::map<std::uint64_t, const BaKeyframe*> kf;
    for (const BaKeyframe& k : problem.keyframes) kf.emplace(k.id, &k);
    double sh = 0, sv = 0;
    for (const BaGnssAnchor& a : problem.gnss_anchors) {
      const Pose& T = kf.at(a.keyframe_id)->T_W_C;
      Eigen::Vector3d e = T.p + T.q * a.p_C_antenna - a.p_W_antenna;
      if (white && a.bias_id) e += bias.at(*a.bias_id)->b_W;
      sh += e.head<2>().squaredNorm();
      sv += e.z() * e.z();
    }
    const double n = static_cast<double>(std::max<std::size_t>(1, problem.gnss_anchors.size()));
    h = std::sqrt(sh / n);
    v = std::sqrt(sv / n);
  };
  if (round == 0) gnss_rms(false, st.gnss_prior_residual_rms_h_m, st.gnss_prior_residual_rms_v_m);

  BaOptions options = config_.ba;
  options.outlier_sigmas = config_.ba.outlier_sigmas;
  if (last && config_.covariance_stride > 0)
    for (std::size_t k = 0; k < registered.size(); k += static_cast<std::size_t>(config_.covariance_stride))
      options.covariance_keyframes.push_back(registered[k].frame);
  if (!problem.keyframes.empty()) st.ba = bundle_adjust(problem, options);
  st.timings.ba_s += seconds_since(t0);
  // The next round's poses: the adjusted ones; an unregistered frame keeps its prior
  // with the correction (T_adjusted T_prior^-1, in W) of the nearest registered frame.
  {
    std::vector<std::optional<Pose>> correction(frames_.size());
    for (const BaKeyframe& k : problem.keyframes) {
      pose[k.id] = k.T_W_C;
      correction[k.id] = k.T_W_C * frames_[k.id].prior.inverse();
    }
    std::optional<std::size_t> previous;
    std::vector<std::optional<std::size_t>> nearest(frames_.size());
    for (std::size_t f = 0; f < frames_.size(); ++f) {
      if (correction[f]) previous = f;
      nearest[f] = previous;
    }
    std::optional<std::size_t> next;
    for (std::size_t f = frames_.size(); f-- > 0;) {
      if (correction[f]) next = f;
      if (correction[f]) continue;
      std::optional<std::size_t> best = nearest[f];
      if (next && (!best || frames_[*next].t_ns - frames_[f].t_ns < frames_[f].t_ns - frames_[*best].t_ns))
        best = next;
      if (best) pose[f] = *correction[*best] * frames_[f].prior;
    }
  }
  if (!last) continue;

  gnss_rms(false, st.gnss_residual_rms_h_m, st.gnss_residual_rms_v_m);
  gnss_rms(true, st.gnss_white_residual_rms_h_m, st.gnss_white_residual_rms_v_m);
  st.reprojection_rms_px = st.ba.reprojection_rms_sigma * config_.pixel_sigma;
  st.reprojection_rms_px_all = st.ba.reprojection_rms_sigma_all * config_.pixel_sigma;
  st.observations = problem.observations.size();
  st.observation_outliers = st.ba.outlier_observations.size();
  st.covariance_error = st.ba.covariance_error;

  }

  // 5. Results.
  std::vector<bool> outlier(problem.observations.size(), false);
  for (const int i : st.ba.outlier_observations) outlier[static_cast<std::size_t>(i)] = true;
  std::map<std::uint64_t, int> inliers_of_frame, inliers_of_point;
  for (std::size_t i = 0; i < problem.observations.size(); ++i) {
    if (outlier[i]) continue;
    ++inliers_of_frame[problem.observations[i].keyframe_id];
    ++inliers_of_point[problem.observations[i].point_id];
  }
  std::map<std::uint64_t, const Matrix6d*> covariance;
  for (const auto& [id, c] : st.ba.keyframe_covariances) covariance.emplace(id, &c);
  st.covariance_frames = covariance.size();
  std::set<std::uint64_t> is_registered;
  for (const Registered& r : registered) is_registered.insert(r.frame);
  for (const BaKeyframe& k : problem.keyframes) {
    if (!is_registered.count(k.id)) continue;
    const FrameData& fd = frames_[k.id];
    RefinedFrame r{.t_ns = fd.t_ns, .sequence = fd.sequence, .T_W_C = k.T_W_C,
                   .inliers = inliers_of_frame[k.id], .covariance = std::nullopt};
    if (const auto c = covariance.find(k.id); c != covariance.end()) r.covariance = *c->second;
    result.frames.push_back(r);
  }
  for (const BaPoint& p : problem.points)
    if (inliers_of_point[p.id] >= 2) result.points.push_back(p.p_W);
  st.frames_registered = result.frames.size();
  st.points = result.points.size();
  st.ba.keyframe_covariances.clear();
  return result;
}

}  // namespace geoposed::slam
