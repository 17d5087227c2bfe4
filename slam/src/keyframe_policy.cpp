#include "geoposed/slam/keyframe_policy.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <vector>

namespace geoposed::slam {

bool is_new_keyframe(const KeyframeCandidate& c, const KeyframePolicyConfig& config) {
  if (c.since_last_keyframe_ns < config.min_interval_ns) return false;
  if (c.since_last_keyframe_ns >= config.max_interval_ns) return true;
  if (c.tracked_points < config.min_tracked_ratio * c.last_keyframe_points) return true;
  return c.median_parallax_rad > config.max_parallax_rad;
}

double median_parallax_rad(const std::map<std::uint64_t, Eigen::Vector3d>& a,
                           const std::map<std::uint64_t, Eigen::Vector3d>& b,
                           const Eigen::Matrix3d& R_a_b, int* common) {
  std::vector<double> angles;
  auto ia = a.begin();
  auto ib = b.begin();
  while (ia != a.end() && ib != b.end()) {
    if (ia->first < ib->first) {
      ++ia;
    } else if (ib->first < ia->first) {
      ++ib;
    } else {
      const Eigen::Vector3d f_b_in_a = R_a_b * ib->second;
      angles.push_back(std::atan2(ia->second.cross(f_b_in_a).norm(), ia->second.dot(f_b_in_a)));
      ++ia;
      ++ib;
    }
  }
  if (common) *common = static_cast<int>(angles.size());
  if (angles.empty()) return 0;
  const auto mid = angles.begin() + static_cast<std::ptrdiff_t>(angles.size() / 2);
  std::nth_element(angles.begin(), mid, angles.end());
  return *mid;
}

}  // namespace geoposed::slam
