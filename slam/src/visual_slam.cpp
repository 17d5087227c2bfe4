#include "geoposed/slam/visual_slam.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>
#include <stdexcept>

#include "geoposed/slam/bundle_adjuster.hpp"
#include "geoposed/slam/camera_model.hpp"
#include "geoposed/slam/correlated_prior.hpp"
#include "geoposed/slam/geometry.hpp"
#include "geoposed/slam/keyframe_descriptors.hpp"
#include "geoposed/slam/keyframe_policy.hpp"

namespace geoposed::slam {
namespace {

using Clock = std::chrono::steady_clock;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

/// Adds the wall time of its scope to a counter (timings only; never to results).
class ScopedTimer {
 public:
  explicit ScopedTimer(double& total) : total_(total), t0_(Clock::now()) {}
  ~ScopedTimer() { total_ += std::chrono::duration<double>(Clock::now() - t0_).count(); }
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;

 private:
  double& total_;
  Clock::time_point t0_;
};

Pose pose_of(const PoseEstimate& e) { return Pose{e.q_WX.normalized(), e.p_WX}; }

double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return Eigen::AngleAxisd(a.conjugate() * b).angle();
}

}  // namespace

VisualSlam::VisualSlam(const CameraCalibration& camera, const Eigen::Vector3d& p_imu_antenna,
                       VisualSlamConfig config)
    : config_(std::move(config)),
      tracker_(CameraModel(camera), config_.tracker),
      T_C_B_(Pose::from_isometry(camera.T_cam_imu)),
      p_C_antenna_(T_C_B_ * p_imu_antenna),
      focal_px_(tracker_.camera().focal_px()),
      loop_closer_(config_.loop) {
  VisionOnlyInitConfig vo = config_.vision_only;
  vo.ransac = ransac();
  vo.triangulation = config_.triangulation;
  vision_only_init_ = VisionOnlyInitialiser(vo);
}

RansacConfig VisualSlam::ransac() const {
  RansacConfig r;
  r.threshold_rad = config_.ransac_threshold_px / focal_px_;
  r.max_iterations = config_.ransac_max_iterations;
  r.seed = config_.ransac_seed;
  return r;
}

std::map<std::uint64_t, Eigen::Vector3d> VisualSlam::bearings_of(const TrackedFrame& t) const {
  std::map<std::uint64_t, Eigen::Vector3d> out;
  for (const Feature& f : t.features) out.emplace(f.id, f.bearing);
  return out;
}

Matrix6d VisualSlam::prior_covariance(const PoseEstimate& prior) const {
  if (prior.covariance && prior.covariance->allFinite()) return *prior.covariance;
  Matrix6d c = Matrix6d::Zero();
  c.diagonal().head<3>().setConstant(config_.prior_sigma_m * config_.prior_sigma_m);
  c.diagonal().tail<3>().setConstant(config_.prior_sigma_rad * config_.prior_sigma_rad);
  return c;
}

bool VisualSlam::passes_gate(const Pose& T_W_C, const PoseEstimate& prior) const {
  const Matrix6d c = prior_covariance(prior);
  const double max_dp =
      config_.gate_sigmas * std::sqrt(c.topLeftCorner<3, 3>().trace()) + config_.gate_margin_m;
  const double max_dtheta =
      config_.gate_sigmas * std::sqrt(c.bottomRightCorner<3, 3>().trace()) +
      config_.gate_margin_rad;
  return (T_W_C.p - prior.p_WX).norm() <= max_dp &&
         angle_between(T_W_C.q, prior.q_WX.normalized()) <= max_dtheta;
}

void VisualSlam::add_gnss(const SlamGnssFix& fix) {
  if (!fix.p_W_antenna.allFinite() || !fix.cov_W.allFinite()) return;
  const auto pos = std::upper_bound(gnss_.begin(), gnss_.end(), fix.t_ns,
                                    [](TimestampNs t, const SlamGnssFix& f) { return t < f.t_ns; });
  gnss_.insert(pos, fix);
}

void VisualSlam::attach_gnss_anchors() {
  for (const auto& [id, kf_const] : map_.keyframes()) {
    Keyframe& kf = map_.keyframe(id);
    if (kf.anchor) continue;
    const SlamGnssFix* best = nullptr;
    for (const SlamGnssFix& f : gnss_) {
      const DurationNs dt = std::abs(f.t_ns - kf.t_ns);
      if (dt <= config_.gnss_anchor_max_dt_ns &&
          (!best || dt < std::abs(best->t_ns - kf.t_ns)))
        best = &f;
    }
    if (!best) continue;
    kf.anchor = BaGnssAnchor{.keyframe_id = id,
                             .p_W_antenna = best->p_W_antenna,
                             .p_C_antenna = p_C_antenna_,
                             .cov_W = best->cov_W,
                             .bias_id = std::nullopt};
    // The bias starts where the Gauss-Markov process predicts it from the latest
    // earlier bias (0, the prior's mean, for the first).
    kf.gnss_bias_W = Eigen::Vector3d::Zero();
    const auto& kfs = map_.keyframes();
    for (auto it = kfs.find(id); it != kfs.begin();) {
      --it;
      if (!it->second.gnss_bias_W) continue;
      *kf.gnss_bias_W = gnss_bias_phi(it->second.t_ns, kf.t_ns) * *it->second.gnss_bias_W;
      break;
    }
  }
}

double VisualSlam::gnss_bias_phi(TimestampNs t_a, TimestampNs t_b) const {
  return std::exp(-std::abs(to_seconds(t_b - t_a)) / config_.gnss_bias_tau_s);
}

void VisualSlam::add_gnss_bias_chain(const std::set<std::uint64_t>& free_ids,
                                     BaProblem& problem) const {
  const auto& kfs = map_.keyframes();
  const double w2 = config_.gnss_white_share * config_.gnss_white_share;
  // The chain's boundary: the newest bias older than the window, held fixed as the
  // keyframes before the window are, and linked to the window's first bias, so the
  // window keeps what the older fixes said about the bias.
  std::optional<std::uint64_t> previous;
  if (!free_ids.empty()) {
    for (auto it = kfs.find(*free_ids.begin()); it != kfs.begin();) {
      --it;
      if (!it->second.gnss_bias_W) continue;
      previous = it->first;
      problem.gnss_biases.push_back(
          BaGnssBias{.id = it->first, .b_W = *it->second.gnss_bias_W, .fixed = true});
      break;
    }
  }
  for (std::uint64_t k : free_ids) {
    const Keyframe& kf = kfs.at(k);
    if (!kf.anchor || !kf.gnss_bias_W) continue;
    BaGnssAnchor anchor = *kf.anchor;
    anchor.cov_W = w2 * kf.anchor->cov_W;
    anchor.bias_id = k;
    problem.gnss_anchors.push_back(anchor);
    problem.gnss_biases.push_back(BaGnssBias{.id = k, .b_W = *kf.gnss_bias_W, .fixed = false});
    const Eigen::Matrix3d Sigma_b = (1.0 - w2) * kf.anchor->cov_W;
    if (previous) {
      const double phi = gnss_bias_phi(kfs.at(*previous).t_ns, kf.t_ns);
      problem.gnss_bias_links.push_back(BaGnssBiasLink{
          .bias_a = *previous, .bias_b = k, .phi = phi, .covariance = (1.0 - phi * phi) * Sigma_b});
    } else {
      problem.gnss_bias_priors.push_back(BaGnssBiasPrior{
          .bias_id = k, .b_prior_W = Eigen::Vector3d::Zero(), .covariance = Sigma_b});
    }
    previous = k;
  }
}

SlamFrameResult VisualSlam::process(const SlamFrame& frame) {
  ++stats_.frames;
  SlamFrameResult result;
  result.t_ns = frame.t_ns;
  if (!frame.prior) ++stats_.frames_without_prior;

  // Fixes older than what any keyframe still to be anchored can use are dropped.
  {
    TimestampNs keep_from = frame.t_ns - 2 * kNanosecondsPerSecond;
    if (!map_.empty()) {
      const auto& kfs = map_.keyframes();
      auto it = kfs.end();
      for (int i = 0; i < config_.local_window && it != kfs.begin(); ++i) --it;
      keep_from = std::min(keep_from, it->second.t_ns);
    }
    keep_from -= kNanosecondsPerSecond;
    gnss_.erase(gnss_.begin(),
                std::lower_bound(gnss_.begin(), gnss_.end(), keep_from,
                                 [](const SlamGnssFix& f, TimestampNs t) { return f.t_ns < t; }));
  }

  std::optional<Eigen::Matrix3d> R_prev_cur;
  std::optional<Pose> prior_pose;
  if (frame.prior) prior_pose = pose_of(*frame.prior);
  if (prior_pose && last_prior_T_W_C_)
    R_prev_cur = (last_prior_T_W_C_->q.conjugate() * prior_pose->q).toRotationMatrix();
  else if (!prior_pose && frame.q_G_C && last_q_G_C_)
    R_prev_cur = (last_q_G_C_->conjugate() * *frame.q_G_C).normalized().toRotationMatrix();
  last_prior_T_W_C_ = prior_pose;
  last_q_G_C_ = frame.q_G_C;

  // Priors arrived (the filter initialised): a vision-only map is not in W; it is
  // retired and a geo-registered map starts from the priors (no Sim(3) registration).
  if (frame.prior && (map_vision_only_ || vision_only_init_.has_reference())) {
    reset_map(result.keyframes);
  }

  TrackedFrame tracked;
  {
    ScopedTimer timer(stats_.timings.front_end_s);
    tracked = tracker_.track(frame.t_ns, frame.image, R_prev_cur);
  }

  const auto lost = [&] {
    if (state_ == TrackingState::kTracking) {
      ++stats_.tracking_losses;
      was_lost_ = true;
    }
    if (!map_.empty()) {
      state_ = TrackingState::kLost;
      if (++lost_in_row_ >= config_.reset_after_lost) reset_map(result.keyframes);
    }
    result.state = state_;
    return result;
  };

  if (!tracked.usable) {
    ++stats_.frames_unusable;
    if (map_.empty()) init_keyframe_.reset();
    return lost();
  }

  ScopedTimer timer(stats_.timings.tracking_s);
  if (map_.empty()) {
    state_ = TrackingState::kNotInitialised;
    result.state = state_;
    if (!frame.prior) {
      if (config_.vision_only_start) vision_only_step(tracked, frame, result);
      return result;
    }
    if (!init_keyframe_ || frame.t_ns - init_keyframe_->t_ns > config_.init_max_span_ns) {
      start_initialisation(tracked, frame);
      return result;
    }
    try_initialise(tracked, frame, result);
    return result;
  }

  std::vector<std::uint64_t> outliers;
  int inliers = 0;
  const std::optional<Pose> T_W_C = track(tracked, outliers, inliers);
  if (!T_W_C) return lost();
  if (frame.prior && !passes_gate(*T_W_C, *frame.prior)) {
    ++stats_.gate_rejections;
    return lost();
  }
  for (std::uint64_t id : outliers) {
    map_.erase_point(id);
    ++stats_.points_culled;
  }
  lost_in_row_ = 0;
  if (was_lost_) {
    ++stats_.recoveries;
    was_lost_ = false;
  }
  state_ = TrackingState::kTracking;
  result.state = state_;
  ++stats_.frames_tracked;
  if (map_vision_only_) ++stats_.frames_vision_only;
  result.vision_only = map_vision_only_;
  result.camera = camera_estimate(frame, *T_W_C, map_vision_only_);

  if (frame.prior || map_vision_only_) {
    const Keyframe& last = map_.last_keyframe();
    const auto bearings = bearings_of(tracked);
    const Eigen::Matrix3d R_last_cur = (last.T_W_C.q.conjugate() * T_W_C->q).toRotationMatrix();
    const KeyframeCandidate candidate{
        .tracked_points = inliers,
        .last_keyframe_points = last_keyframe_tracked_,
        .since_last_keyframe_ns = frame.t_ns - last.t_ns,
        .median_parallax_rad = median_parallax_rad(last.bearings, bearings, R_last_cur)};
    if (is_new_keyframe(candidate, config_.keyframes)) {
      {
        ScopedTimer ba_timer(stats_.timings.local_ba_s);
        add_keyframe(tracked, frame, *T_W_C, result);
      }
      if (config_.loop.enabled) close_loop(tracked, frame, result);
    }
  }
  return result;
}

PoseEstimate VisualSlam::camera_estimate(const SlamFrame& frame, const Pose& T_W_C,
                                         bool vision_only) const {
  PoseEstimate camera;
  camera.t_ns = frame.t_ns;
  camera.frame = PoseFrame::kCamera;
  camera.source = PoseSource::kSlam;
  camera.p_WX = T_W_C.p;
  camera.q_WX = T_W_C.q;
  if (frame.prior) camera.v_WX = frame.prior->v_WX;
  // A vision-only pose is not in W (arbitrary scale and placement): not for clients.
  camera.initialised = !vision_only;
  return camera;
}

void VisualSlam::vision_only_step(const TrackedFrame& tracked, const SlamFrame& frame,
                                  SlamFrameResult& result) {
  std::optional<Eigen::Quaterniond> q_W_C;
  if (frame.q_G_C) q_W_C = *frame.q_G_C;
  const VisionOnlyStep step = vision_only_init_.process(frame.t_ns, bearings_of(tracked), q_W_C);
  if (step.new_reference && step.T_W_C) {
    reference_keyframes_.push_back(KeyframeUpdate{
        .keyframe_id = next_keyframe_id_++, .revision = 0, .t_ns = frame.t_ns, .T_W_C = *step.T_W_C});
    result.keyframes.push_back(reference_keyframes_.back());
  }
  if (step.map) {
    std::erase_if(reference_keyframes_,
                  [&](const KeyframeUpdate& k) { return k.t_ns == step.map->t0_ns; });
    install_vision_only_map(*step.map, result);
    if (state_ != TrackingState::kTracking) return;
  } else if (!step.T_W_C) {
    return;
  } else {
    ++stats_.frames_rotation_only;
  }
  ++stats_.frames_tracked;
  ++stats_.frames_vision_only;
  result.vision_only = true;
  result.state = state_;
  result.camera = camera_estimate(frame, *step.T_W_C, true);
}

void VisualSlam::install_vision_only_map(const VisionOnlyMap& m, SlamFrameResult& result) {
  const auto keyframe = [&](TimestampNs t, const Pose& T_W_C,
                            const std::map<std::uint64_t, Eigen::Vector3d>& bearings) {
    Keyframe kf;
    kf.id = next_keyframe_id_++;
    kf.t_ns = t;
    kf.T_W_C = T_W_C;
    kf.T_W_C_prior = T_W_C;
    kf.bearings = bearings;
    kf.has_prior = false;
    kf.gauge_fixed = true;
    return kf;
  };
  Keyframe first = keyframe(m.t0_ns, m.T_W_C0, m.bearings0);
  Keyframe second = keyframe(m.t1_ns, m.T_W_C1, m.bearings1);
  const std::uint64_t id0 = first.id, id1 = second.id;
  map_.add_keyframe(std::move(first));
  map_.add_keyframe(std::move(second));
  for (const auto& [id, p] : m.points) map_.set_point(id, p, {id0, id1});
  map_vision_only_ = true;
  stats_.keyframes += 2;
  ++stats_.maps;
  ++stats_.vision_only_maps;
  {
    ScopedTimer timer(stats_.timings.local_ba_s);
    bundle_adjust_window(0, config_.local_ba, BaScope::kLocal, result.keyframes);
    ++stats_.local_bas;
  }
  if (map_.points().size() < static_cast<std::size_t>(config_.min_tracking_inliers)) {
    reset_map(result.keyframes);
    return;
  }
  last_keyframe_tracked_ = static_cast<int>(map_.points().size());
  state_ = TrackingState::kTracking;
  lost_in_row_ = 0;
  result.keyframe = true;
}

void VisualSlam::start_initialisation(const TrackedFrame& tracked, const SlamFrame& frame) {
  init_keyframe_.reset();
  if (static_cast<int>(tracked.features.size()) < config_.init_min_features) return;
  Keyframe kf;
  kf.t_ns = frame.t_ns;
  kf.T_W_C = pose_of(*frame.prior);
  kf.T_W_C_prior = kf.T_W_C;
  kf.prior_covariance = prior_covariance(*frame.prior);
  kf.bearings = bearings_of(tracked);
  init_keyframe_ = std::move(kf);
}

bool VisualSlam::try_initialise(const TrackedFrame& tracked, const SlamFrame& frame,
                                SlamFrameResult& result) {
  const Keyframe& k0 = *init_keyframe_;
  const Pose T_W_C1 = pose_of(*frame.prior);
  const auto bearings = bearings_of(tracked);
  const Eigen::Matrix3d R_0_1 = (k0.T_W_C.q.conjugate() * T_W_C1.q).toRotationMatrix();
  int common = 0;
  const double parallax = median_parallax_rad(k0.bearings, bearings, R_0_1, &common);
  if (common < config_.init_min_features) {
    start_initialisation(tracked, frame);
    return false;
  }
  if (parallax < config_.init_min_parallax_rad) return false;

  std::vector<std::uint64_t> ids;
  Bearings f0, f1;
  for (const auto& [id, f] : bearings) {
    const auto it = k0.bearings.find(id);
    if (it == k0.bearings.end()) continue;
    ids.push_back(id);
    f0.push_back(it->second);
    f1.push_back(f);
  }
  const RelativePoseResult rel = relative_pose_ransac(f0, f1, ransac());
  if (!rel.ok || static_cast<int>(rel.inliers.size()) < config_.init_min_points) return false;

  // Metric and in W at once: the points from the priors' poses (their baseline).
  std::vector<std::pair<std::uint64_t, Eigen::Vector3d>> points;
  for (int i : rel.inliers) {
    const auto p = triangulate({View{k0.T_W_C, f0[i]}, View{T_W_C1, f1[i]}},
                               config_.triangulation);
    if (p) points.emplace_back(ids[i], *p);
  }
  if (static_cast<int>(points.size()) < config_.init_min_points) return false;

  Keyframe first = *init_keyframe_;
  first.id = next_keyframe_id_++;
  Keyframe second;
  second.id = next_keyframe_id_++;
  second.t_ns = frame.t_ns;
  second.T_W_C = T_W_C1;
  second.T_W_C_prior = T_W_C1;
  second.prior_covariance = prior_covariance(*frame.prior);
  second.bearings = bearings;
  const std::uint64_t id0 = first.id, id1 = second.id;
  map_.add_keyframe(std::move(first));
  map_.add_keyframe(std::move(second));
  init_keyframe_.reset();
  for (const auto& [id, p] : points) map_.set_point(id, p, {id0, id1});
  stats_.keyframes += 2;
  ++stats_.maps;
  {
    ScopedTimer timer(stats_.timings.local_ba_s);
    bundle_adjust_window(0, config_.local_ba, BaScope::kLocal, result.keyframes);
    ++stats_.local_bas;
  }
  if (map_.points().size() < static_cast<std::size_t>(config_.min_tracking_inliers)) {
    reset_map(result.keyframes);
    return false;
  }
  last_keyframe_tracked_ = static_cast<int>(map_.points().size());
  state_ = TrackingState::kTracking;
  lost_in_row_ = 0;
  if (was_lost_) {
    ++stats_.recoveries;
    was_lost_ = false;
  }
  ++stats_.frames_tracked;
  const Keyframe& kf = map_.last_keyframe();
  PoseEstimate camera;
  camera.t_ns = frame.t_ns;
  camera.frame = PoseFrame::kCamera;
  camera.source = PoseSource::kSlam;
  camera.p_WX = kf.T_W_C.p;
  camera.q_WX = kf.T_W_C.q;
  camera.v_WX = frame.prior->v_WX;
  camera.initialised = true;
  result.camera = camera;
  result.keyframe = true;
  result.state = state_;
  return true;
}

std::optional<Pose> VisualSlam::track(const TrackedFrame& tracked,
                                      std::vector<std::uint64_t>& outliers, int& inliers) {
  std::vector<std::uint64_t> ids;
  Bearings f_C;
  std::vector<Eigen::Vector3d> p_W;
  for (const Feature& f : tracked.features) {
    const MapPoint* p = map_.point(f.id);
    if (!p) continue;
    ids.push_back(f.id);
    f_C.push_back(f.bearing);
    p_W.push_back(p->p_W);
  }
  inliers = 0;
  if (static_cast<int>(ids.size()) < config_.min_tracking_inliers) return std::nullopt;
  const AbsolutePoseResult abs = absolute_pose_ransac(f_C, p_W, ransac());
  if (!abs.ok || static_cast<int>(abs.inliers.size()) < config_.min_tracking_inliers)
    return std::nullopt;
  inliers = static_cast<int>(abs.inliers.size());
  std::vector<bool> is_inlier(ids.size(), false);
  for (int i : abs.inliers) is_inlier[static_cast<std::size_t>(i)] = true;
  outliers.clear();
  for (std::size_t i = 0; i < ids.size(); ++i)
    if (!is_inlier[i]) outliers.push_back(ids[i]);
  return abs.T_W_C;
}

void VisualSlam::add_keyframe(const TrackedFrame& tracked, const SlamFrame& frame,
                              const Pose& T_W_C, SlamFrameResult& result) {
  Keyframe kf;
  kf.id = next_keyframe_id_++;
  kf.t_ns = frame.t_ns;
  kf.T_W_C = T_W_C;
  if (frame.prior) {
    kf.T_W_C_prior = pose_of(*frame.prior);
    kf.prior_covariance = prior_covariance(*frame.prior);
  } else {
    kf.T_W_C_prior = T_W_C;
    kf.has_prior = false;
  }
  kf.bearings = bearings_of(tracked);
  const std::uint64_t id = kf.id;
  map_.add_keyframe(std::move(kf));
  ++stats_.keyframes;
  for (const auto& [fid, f] : map_.keyframe(id).bearings)
    if (map_.point(fid)) map_.add_observation(fid, id);
  triangulate_new_points(id);
  bundle_adjust_window(config_.local_window, config_.local_ba, BaScope::kLocal, result.keyframes);
  ++stats_.local_bas;
  last_keyframe_tracked_ = 0;
  for (const auto& [fid, f] : map_.keyframe(id).bearings)
    if (map_.point(fid)) ++last_keyframe_tracked_;
  result.keyframe = true;
}

void VisualSlam::triangulate_new_points(std::uint64_t keyframe_id) {
  const Keyframe& kf = map_.keyframe(keyframe_id);
  // The earlier keyframes of the local window.
  std::vector<const Keyframe*> earlier;
  {
    const auto& kfs = map_.keyframes();
    auto it = kfs.find(keyframe_id);
    for (int i = 1; i < config_.local_window && it != kfs.begin(); ++i) {
      --it;
      earlier.push_back(&it->second);
    }
  }
  for (const auto& [fid, f] : kf.bearings) {
    if (map_.point(fid)) continue;
    std::vector<View> views{View{kf.T_W_C, f}};
    std::vector<std::uint64_t> kfs{keyframe_id};
    for (const Keyframe* e : earlier) {
      const auto it = e->bearings.find(fid);
      if (it == e->bearings.end()) continue;
      views.push_back(View{e->T_W_C, it->second});
      kfs.push_back(e->id);
    }
    if (views.size() < 2) continue;
    if (const auto p = triangulate(views, config_.triangulation))
      map_.set_point(fid, *p, std::move(kfs));
  }
}

void VisualSlam::close_loop(const TrackedFrame& tracked, const SlamFrame& frame,
                            SlamFrameResult& result) {
  std::optional<LoopClosure> loop;
  {
    ScopedTimer timer(stats_.timings.loop_closure_s);
    Keyframe& kf = map_.last_keyframe();
    kf.descriptors = compute_descriptors(frame.image, tracked.features);
    loop = loop_closer_.detect(map_, kf.id, ransac());
    if (loop && !loop->retired_map) {
      loop_closer_.merge(map_, *loop);
    } else if (loop) {
      // The old map is retired: the keyframe's pose in it is the constraint.
      const LoopCloserConfig& c = config_.loop;
      Matrix6d cov = Matrix6d::Zero();
      cov.diagonal().head<3>().setConstant(c.retired_prior_sigma_m * c.retired_prior_sigma_m);
      cov.diagonal().tail<3>().setConstant(c.retired_prior_sigma_rad * c.retired_prior_sigma_rad);
      kf.loop_prior = BaPosePrior{.keyframe_id = kf.id, .T_W_C = loop->T_W_C_verified, .covariance = cov};
      loop_closer_.closed_against_retired(*loop, kf.t_ns);
    }
    const LoopCloserStats& s = loop_closer_.stats();
    stats_.loop_candidates_tried = s.candidates_tried;
    stats_.loop_verified = s.verified;
    stats_.loop_closures = s.closed;
    stats_.loop_points_merged = s.points_merged;
  }
  if (!loop) return;
  // The merged points tie the new keyframe to the old ones: the whole map is adjusted.
  ScopedTimer timer(stats_.timings.global_ba_s);
  bundle_adjust_window(0, config_.global_ba, BaScope::kGlobal, result.keyframes);
  ++stats_.global_bas;
  last_keyframe_tracked_ = 0;
  for (const auto& [fid, f] : map_.last_keyframe().bearings)
    if (map_.point(fid)) ++last_keyframe_tracked_;
}

void VisualSlam::bundle_adjust_window(int window, const BaOptions& options, BaScope scope,
                                      std::vector<KeyframeUpdate>& updates) {
  if (map_.empty()) return;
  attach_gnss_anchors();
  const auto& kfs = map_.keyframes();
  std::set<std::uint64_t> window_ids, free_ids;
  {
    auto it = kfs.end();
    for (int i = 0; (window <= 0 || i < window) && it != kfs.begin(); ++i) {
      --it;
      window_ids.insert(it->first);
      if (!it->second.gauge_fixed) free_ids.insert(it->first);
    }
  }
  const std::uint64_t first_free = *window_ids.begin();
  BaProblem problem;
  std::set<std::uint64_t> fixed_ids;
  // The gauge of a vision-only map: its first keyframes are always held.
  for (std::uint64_t k : window_ids)
    if (!free_ids.count(k)) fixed_ids.insert(k);
  std::vector<std::uint64_t> point_ids;
  for (const auto& [pid, p] : map_.points()) {
    const bool seen = std::any_of(p.keyframes.begin(), p.keyframes.end(),
                                  [&](std::uint64_t k) { return window_ids.count(k) > 0; });
    if (!seen) continue;
    point_ids.push_back(pid);
    for (std::uint64_t k : p.keyframes)
      if (!free_ids.count(k)) fixed_ids.insert(k);
  }
  // The keyframe before the window anchors the first relative-pose prior.
  std::optional<std::uint64_t> before;
  {
    auto it = kfs.find(first_free);
    if (it != kfs.begin()) before = std::prev(it)->first;
  }
  if (before) fixed_ids.insert(*before);

  for (std::uint64_t k : fixed_ids)
    problem.keyframes.push_back(BaKeyframe{.id = k, .T_W_C = kfs.at(k).T_W_C, .fixed = true});
  for (std::uint64_t k : free_ids)
    problem.keyframes.push_back(BaKeyframe{.id = k, .T_W_C = kfs.at(k).T_W_C, .fixed = false});
  const double sigma = config_.pixel_sigma / focal_px_;
  for (std::uint64_t pid : point_ids) {
    const MapPoint& p = map_.points().at(pid);
    problem.points.push_back(BaPoint{.id = pid, .p_W = p.p_W, .fixed = false});
    for (std::uint64_t k : p.keyframes) {
      const Eigen::Vector3d& f = kfs.at(k).bearings.at(pid);
      if (f.z() < 1e-3) continue;
      problem.observations.push_back(BaObservation{
          .keyframe_id = k, .point_id = pid, .xy = f.head<2>() / f.z(), .sigma = sigma});
    }
  }
  std::optional<std::uint64_t> previous = before;
  for (std::uint64_t k : free_ids) {
    const Keyframe& kf = kfs.at(k);
    if (kf.has_prior) {
      // The filter's errors are time-correlated: each prior counts as dt / tau of an
      // independent look (correlated_prior.hpp). Position: after the map's first only.
      const auto it = kfs.find(k);
      const bool first = it == kfs.begin();
      const double dt = first ? to_seconds(config_.keyframes.max_interval_ns)
                              : std::max(to_seconds(kf.t_ns - std::prev(it)->second.t_ns), 1e-3);
      // Orientation: in the global adjustments only, unless configured (a local window
      // holds its older keyframes fixed, so the map's yaw is theirs already).
      const bool orientation =
          scope == BaScope::kGlobal || config_.pose_prior_orientation_deweighting_in_local_ba;
      const PriorDeweighting f{
          .position = first ? 1.0 : correlation_factor(config_.pose_prior_position_correlation_s, dt),
          .tilt = orientation ? correlation_factor(config_.pose_prior_tilt_correlation_s, dt) : 1.0,
          .yaw = orientation ? correlation_factor(config_.pose_prior_yaw_correlation_s, dt) : 1.0};
      const Matrix6d cov = deweighted_prior_covariance(kf.prior_covariance, kf.T_W_C_prior.q, f);
      problem.pose_priors.push_back(
          BaPosePrior{.keyframe_id = k, .T_W_C = kf.T_W_C_prior, .covariance = cov});
    }
    if (kf.anchor && !config_.gnss_bias) problem.gnss_anchors.push_back(*kf.anchor);
    if (kf.loop_prior) problem.pose_priors.push_back(*kf.loop_prior);
    if (previous && kf.has_prior && kfs.at(*previous).has_prior) {
      const Keyframe& a = kfs.at(*previous);
      const double dt = to_seconds(kf.t_ns - a.t_ns);
      const double sp = config_.relative_sigma_m_floor + config_.relative_sigma_m_per_s * dt;
      const double sr = config_.relative_sigma_rad_floor + config_.relative_sigma_rad_per_s * dt;
      Matrix6d c = Matrix6d::Zero();
      c.diagonal().head<3>().setConstant(sp * sp);
      c.diagonal().tail<3>().setConstant(sr * sr);
      problem.relative_poses.push_back(BaRelativePose{.keyframe_a = a.id,
                                                      .keyframe_b = k,
                                                      .T_Ca_Cb = a.T_W_C_prior.inverse() *
                                                                 kf.T_W_C_prior,
                                                      .covariance = c});
    }
    previous = k;
  }
  if (config_.gnss_bias) add_gnss_bias_chain(free_ids, problem);

  BaOptions opts = options;
  opts.outlier_sigmas = config_.cull_error_px / config_.pixel_sigma;
  const BaReport report = bundle_adjust(problem, opts);

  for (const BaKeyframe& k : problem.keyframes)
    if (!k.fixed) map_.keyframe(k.id).T_W_C = k.T_W_C;
  for (const BaGnssBias& b : problem.gnss_biases)
    if (!b.fixed) map_.keyframe(b.id).gnss_bias_W = b.b_W;
  std::map<std::uint64_t, Eigen::Vector3d> moved;
  for (const BaPoint& p : problem.points) moved.emplace(p.id, p.p_W);
  for (const auto& [pid, p_W] : moved)
    if (const MapPoint* p = map_.point(pid)) map_.set_point(pid, p_W, p->keyframes);
  const std::size_t before_cull = map_.points().size();
  for (int i : report.outlier_observations) {
    const BaObservation& o = problem.observations.at(static_cast<std::size_t>(i));
    map_.remove_observation(o.point_id, o.keyframe_id);
  }
  stats_.points_culled += before_cull - map_.points().size();

  for (std::uint64_t k : window_ids) {
    Keyframe& kf = map_.keyframe(k);
    if (kf.gauge_fixed && kf.published) continue;  // held: published once, never moved
    kf.revision = kf.published ? kf.revision + 1 : 0;
    kf.published = true;
    updates.push_back(
        KeyframeUpdate{.keyframe_id = k, .revision = kf.revision, .t_ns = kf.t_ns, .T_W_C = kf.T_W_C});
  }
}

void VisualSlam::reset_map(std::vector<KeyframeUpdate>& updates) {
  if (!map_.empty()) {
    {
      ScopedTimer timer(stats_.timings.global_ba_s);
      bundle_adjust_window(0, config_.global_ba, BaScope::kGlobal, updates);
      ++stats_.global_bas;
    }
    for (const auto& [id, kf] : map_.keyframes())
      retired_keyframes_.push_back(
          KeyframeUpdate{.keyframe_id = id, .revision = kf.revision, .t_ns = kf.t_ns, .T_W_C = kf.T_W_C});
    for (const auto& [id, p] : map_.points()) retired_points_.push_back(p.p_W);
    loop_closer_.archive(map_);
    ++stats_.map_resets;
  }
  map_.clear();
  init_keyframe_.reset();
  vision_only_init_.reset();
  map_vision_only_ = false;
  lost_in_row_ = 0;
  state_ = TrackingState::kNotInitialised;
}

std::vector<KeyframeUpdate> VisualSlam::finish() {
  std::vector<KeyframeUpdate> updates;
  ScopedTimer timer(stats_.timings.global_ba_s);
  if (!map_.empty()) {
    bundle_adjust_window(0, config_.global_ba, BaScope::kGlobal, updates);
    ++stats_.global_bas;
  }
  return updates;
}

std::vector<KeyframeUpdate> VisualSlam::all_keyframes() const {
  std::vector<KeyframeUpdate> out = retired_keyframes_;
  out.insert(out.end(), reference_keyframes_.begin(), reference_keyframes_.end());
  for (const auto& [id, kf] : map_.keyframes())
    out.push_back(
        KeyframeUpdate{.keyframe_id = id, .revision = kf.revision, .t_ns = kf.t_ns, .T_W_C = kf.T_W_C});
  std::stable_sort(out.begin(), out.end(),
                   [](const KeyframeUpdate& a, const KeyframeUpdate& b) { return a.t_ns < b.t_ns; });
  return out;
}

std::vector<Eigen::Vector3d> VisualSlam::all_points() const {
  std::vector<Eigen::Vector3d> out = retired_points_;
  for (const auto& [id, p] : map_.points()) out.push_back(p.p_W);
  return out;
}

}  // namespace geoposed::slam
