#include "geoposed/slam/loop_closer.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <set>

namespace geoposed::slam {
namespace {

Eigen::Vector3d optical_axis(const Pose& T_W_C) { return T_W_C.q * Eigen::Vector3d::UnitZ(); }

double position_sigma(const Keyframe& a, const Keyframe& b) {
  const double var = a.prior_covariance.topLeftCorner<3, 3>().trace() +
                     b.prior_covariance.topLeftCorner<3, 3>().trace();
  return std::isfinite(var) && var > 0 ? std::sqrt(var) : 0.0;
}

cv::Mat to_mat(const std::vector<const OrbDescriptor*>& ds) {
  cv::Mat m(static_cast<int>(ds.size()), 32, CV_8U);
  for (int r = 0; r < m.rows; ++r)
    std::memcpy(m.ptr<std::uint8_t>(r), ds[static_cast<std::size_t>(r)]->data(), 32);
  return m;
}

/// For each query row, the train index of its best match when it passes the distance and
/// ratio tests; -1 otherwise.
std::vector<int> best_matches(const cv::Mat& query, const cv::Mat& train, int max_hamming,
                              double ratio) {
  std::vector<int> best(static_cast<std::size_t>(query.rows), -1);
  if (query.empty() || train.empty()) return best;
  cv::BFMatcher matcher(cv::NORM_HAMMING);
  std::vector<std::vector<cv::DMatch>> knn;
  matcher.knnMatch(query, train, knn, 2);
  for (const auto& m : knn) {
    if (m.empty() || m[0].distance > static_cast<float>(max_hamming)) continue;
    if (m.size() > 1 && m[0].distance >= static_cast<float>(ratio) * m[1].distance) continue;
    best[static_cast<std::size_t>(m[0].queryIdx)] = m[0].trainIdx;
  }
  return best;
}

}  // namespace

LoopCloser::LoopCloser(LoopCloserConfig config) : config_(config) {}

std::vector<std::uint64_t> LoopCloser::candidates(const SlamMap& map, std::uint64_t current) const {
  return candidates_in(map, map, current, true);
}

std::vector<std::uint64_t> LoopCloser::candidates_in(const SlamMap& old_map, const SlamMap& map,
                                                     std::uint64_t current, bool same_map) const {
  std::vector<std::uint64_t> out;
  const auto cur_it = map.keyframes().find(current);
  if (cur_it == map.keyframes().end() || cur_it->second.descriptors.empty()) return out;
  const Keyframe& cur = cur_it->second;
  // Keyframes already connected to the current one through a shared point are no loop.
  std::set<std::uint64_t> connected;
  for (const auto& [fid, f] : cur.bearings)
    if (const MapPoint* p = map.point(fid))
      connected.insert(p->keyframes.begin(), p->keyframes.end());
  const Eigen::Vector3d axis = optical_axis(cur.T_W_C);
  std::vector<std::pair<double, std::uint64_t>> scored;
  for (const auto& [id, kf] : old_map.keyframes()) {
    if (same_map && (id == current || connected.count(id))) continue;
    if (kf.descriptors.empty()) continue;
    if (cur.t_ns - kf.t_ns < config_.min_age_ns) continue;
    const double d = (kf.T_W_C.p - cur.T_W_C.p).norm();
    if (d > config_.search_radius_m + config_.search_sigmas * position_sigma(cur, kf)) continue;
    const double c = std::clamp(axis.dot(optical_axis(kf.T_W_C)), -1.0, 1.0);
    if (std::acos(c) > config_.max_view_angle_rad) continue;
    scored.emplace_back(d, id);
  }
  std::sort(scored.begin(), scored.end());
  for (const auto& [d, id] : scored) {
    if (static_cast<int>(out.size()) >= config_.max_candidates) break;
    out.push_back(id);
  }
  return out;
}

LoopVerification LoopCloser::verify(const SlamMap& map, std::uint64_t current, std::uint64_t old,
                                    const RansacConfig& ransac) const {
  return verify_in(map, map, current, old, ransac);
}

LoopVerification LoopCloser::verify_in(const SlamMap& old_map, const SlamMap& map,
                                       std::uint64_t current, std::uint64_t old,
                                       const RansacConfig& ransac) const {
  LoopVerification out;
  const auto& kfs = old_map.keyframes();
  const auto cur_it = map.keyframes().find(current), old_it = kfs.find(old);
  if (cur_it == map.keyframes().end() || old_it == kfs.end()) {
    out.rejected = "no such keyframe";
    return out;
  }
  const Keyframe& cur = cur_it->second;

  // The old side: map points of the candidate and its neighbours, each with the
  // descriptor of the observing keyframe nearest the candidate in time.
  std::set<std::uint64_t> old_kfs{old};
  {
    auto it = old_it;
    for (int i = 0; i < config_.neighbour_keyframes && it != kfs.begin(); ++i)
      old_kfs.insert((--it)->first);
    it = old_it;
    for (int i = 0; i < config_.neighbour_keyframes && std::next(it) != kfs.end(); ++i)
      old_kfs.insert((++it)->first);
    if (&old_map == &map) old_kfs.erase(current);
  }
  std::vector<std::uint64_t> old_ids;
  std::vector<const OrbDescriptor*> old_desc;
  {
    std::set<std::uint64_t> seen;
    for (std::uint64_t k : old_kfs)
      for (const auto& [fid, f] : kfs.at(k).bearings) {
        const MapPoint* p = old_map.point(fid);
        if (!p || !seen.insert(fid).second) continue;
        const OrbDescriptor* best = nullptr;
        TimestampNs best_dt = 0;
        for (std::uint64_t o : p->keyframes) {
          const Keyframe& okf = kfs.at(o);
          const auto d = okf.descriptors.find(fid);
          if (d == okf.descriptors.end()) continue;
          const TimestampNs dt = std::abs(okf.t_ns - old_it->second.t_ns);
          if (!best || dt < best_dt) {
            best = &d->second;
            best_dt = dt;
          }
        }
        if (!best) continue;
        old_ids.push_back(fid);
        old_desc.push_back(best);
      }
  }
  // The current side: every feature of the keyframe that has a descriptor and is not
  // already one of the old points.
  std::vector<std::uint64_t> cur_ids;
  std::vector<const OrbDescriptor*> cur_desc;
  for (const auto& [fid, d] : cur.descriptors) {
    if (!cur.bearings.count(fid)) continue;
    cur_ids.push_back(fid);
    cur_desc.push_back(&d);
  }
  if (static_cast<int>(old_ids.size()) < config_.min_matches ||
      static_cast<int>(cur_ids.size()) < config_.min_matches) {
    out.rejected = "no descriptors";
    return out;
  }

  const cv::Mat cur_m = to_mat(cur_desc), old_m = to_mat(old_desc);
  const std::vector<int> fwd = best_matches(cur_m, old_m, config_.max_hamming, config_.ratio);
  const std::vector<int> bwd = best_matches(old_m, cur_m, config_.max_hamming, config_.ratio);
  std::vector<std::pair<std::uint64_t, std::uint64_t>> matches;
  Bearings f_C;
  std::vector<Eigen::Vector3d> p_W;
  for (std::size_t i = 0; i < fwd.size(); ++i) {
    const int j = fwd[i];
    if (j < 0 || bwd[static_cast<std::size_t>(j)] != static_cast<int>(i)) continue;  // mutual
    matches.emplace_back(cur_ids[i], old_ids[static_cast<std::size_t>(j)]);
    f_C.push_back(cur.bearings.at(cur_ids[i]));
    p_W.push_back(old_map.point(old_ids[static_cast<std::size_t>(j)])->p_W);
  }
  out.matches = static_cast<int>(matches.size());
  if (out.matches < config_.min_matches) {
    out.rejected = "too few matches";
    return out;
  }

  const AbsolutePoseResult abs = absolute_pose_ransac(f_C, p_W, ransac);
  if (abs.ok) out.inliers = static_cast<int>(abs.inliers.size());
  if (!abs.ok || out.inliers < config_.min_inliers) {
    out.rejected = "ransac";
    return out;
  }
  // The correction must be one the search allowed (a loop, not a look-alike elsewhere).
  const double dp = (abs.T_W_C.p - cur.T_W_C.p).norm();
  const double dtheta = Eigen::AngleAxisd(abs.T_W_C.q.conjugate() * cur.T_W_C.q).angle();
  if (dp > config_.search_radius_m + config_.search_sigmas * position_sigma(cur, old_it->second) ||
      dtheta > config_.max_correction_rad) {
    out.rejected = "correction";
    return out;
  }

  LoopClosure loop;
  loop.current_keyframe = current;
  loop.old_keyframe = old;
  loop.retired_map = &old_map != &map;
  loop.T_W_C_verified = abs.T_W_C;
  loop.matches = static_cast<int>(matches.size());
  for (int i : abs.inliers) loop.merges.push_back(matches[static_cast<std::size_t>(i)]);
  std::sort(loop.merges.begin(), loop.merges.end());
  out.loop = std::move(loop);
  return out;
}

std::optional<LoopClosure> LoopCloser::detect(const SlamMap& map, std::uint64_t current,
                                              const RansacConfig& ransac) {
  if (!config_.enabled) return std::nullopt;
  const auto cur_it = map.keyframes().find(current);
  if (cur_it == map.keyframes().end()) return std::nullopt;
  if (last_closure_t_ns_ && cur_it->second.t_ns - *last_closure_t_ns_ < config_.min_interval_ns)
    return std::nullopt;
  for (std::uint64_t old : candidates(map, current)) {
    ++stats_.candidates_tried;
    LoopVerification v = verify(map, current, old, ransac);
    if (v.loop) {
      ++stats_.verified;
      return v.loop;
    }
  }
  for (auto r = retired_.rbegin(); r != retired_.rend(); ++r)
    for (std::uint64_t old : candidates_in(*r, map, current, false)) {
      ++stats_.candidates_tried;
      LoopVerification v = verify_in(*r, map, current, old, ransac);
      if (v.loop) {
        ++stats_.verified;
        return v.loop;
      }
    }
  return std::nullopt;
}

void LoopCloser::archive(const SlamMap& map) {
  if (!config_.enabled || map.empty() || config_.max_retired_maps <= 0) return;
  retired_.push_back(map);
  while (static_cast<int>(retired_.size()) > config_.max_retired_maps)
    retired_.erase(retired_.begin());
}

void LoopCloser::closed_against_retired(const LoopClosure& loop, TimestampNs t_ns) {
  (void)loop;
  ++stats_.closed;
  last_closure_t_ns_ = t_ns;
}

int LoopCloser::merge(SlamMap& map, const LoopClosure& loop) {
  int merged = 0;
  for (const auto& [fid, old_id] : loop.merges) {
    if (fid == old_id) continue;
    const MapPoint* old_point = map.point(old_id);
    if (!old_point) continue;
    const Eigen::Vector3d p_W = old_point->p_W;  // the old map's, seen by more keyframes
    const std::vector<std::uint64_t> old_observers = old_point->keyframes;
    std::vector<std::uint64_t> observers;
    if (const MapPoint* p = map.point(fid))
      observers = p->keyframes;
    else
      observers.push_back(loop.current_keyframe);
    for (std::uint64_t k : old_observers) {
      Keyframe& kf = map.keyframe(k);
      const auto b = kf.bearings.find(old_id);
      if (b == kf.bearings.end()) continue;
      // A keyframe that holds both ids keeps its own view of the new feature.
      if (!kf.bearings.count(fid)) {
        kf.bearings.emplace(fid, b->second);
        if (const auto d = kf.descriptors.find(old_id); d != kf.descriptors.end())
          kf.descriptors.emplace(fid, d->second);
        observers.push_back(k);
      }
      kf.bearings.erase(old_id);
      kf.descriptors.erase(old_id);
    }
    map.erase_point(old_id);
    map.set_point(fid, p_W, std::move(observers));
    ++merged;
  }
  ++stats_.closed;
  stats_.points_merged += static_cast<std::uint64_t>(merged);
  last_closure_t_ns_ = map.keyframes().at(loop.current_keyframe).t_ns;
  return merged;
}

}  // namespace geoposed::slam
