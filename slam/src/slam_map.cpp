#include "geoposed/slam/slam_map.hpp"

#include <algorithm>
#include <stdexcept>

namespace geoposed::slam {

const MapPoint* SlamMap::point(std::uint64_t id) const {
  const auto it = points_.find(id);
  return it == points_.end() ? nullptr : &it->second;
}

Keyframe& SlamMap::add_keyframe(Keyframe keyframe) {
  if (!keyframes_.empty() && keyframe.id <= keyframes_.rbegin()->first)
    throw std::invalid_argument("SlamMap: keyframe ids must increase");
  const std::uint64_t id = keyframe.id;
  return keyframes_.emplace(id, std::move(keyframe)).first->second;
}

void SlamMap::set_point(std::uint64_t id, const Eigen::Vector3d& p_W,
                        std::vector<std::uint64_t> keyframes) {
  std::sort(keyframes.begin(), keyframes.end());
  keyframes.erase(std::unique(keyframes.begin(), keyframes.end()), keyframes.end());
  MapPoint& p = points_[id];
  p.id = id;
  p.p_W = p_W;
  p.keyframes = std::move(keyframes);
  if (p.keyframes.size() < 2) points_.erase(id);
}

void SlamMap::add_observation(std::uint64_t id, std::uint64_t keyframe_id) {
  const auto it = points_.find(id);
  if (it == points_.end()) return;
  auto& kfs = it->second.keyframes;
  const auto pos = std::lower_bound(kfs.begin(), kfs.end(), keyframe_id);
  if (pos == kfs.end() || *pos != keyframe_id) kfs.insert(pos, keyframe_id);
}

void SlamMap::remove_observation(std::uint64_t id, std::uint64_t keyframe_id) {
  const auto it = points_.find(id);
  if (it == points_.end()) return;
  auto& kfs = it->second.keyframes;
  kfs.erase(std::remove(kfs.begin(), kfs.end(), keyframe_id), kfs.end());
  if (const auto kf = keyframes_.find(keyframe_id); kf != keyframes_.end())
    kf->second.bearings.erase(id);
  if (kfs.size() < 2) points_.erase(it);
}

void SlamMap::erase_point(std::uint64_t id) { points_.erase(id); }

void SlamMap::clear() {
  keyframes_.clear();
  points_.clear();
}

}  // namespace geoposed::slam
