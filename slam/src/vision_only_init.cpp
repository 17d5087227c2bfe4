#include "geoposed/slam/vision_only_init.hpp"

#include "geoposed/slam/keyframe_policy.hpp"

namespace geoposed::slam {

void VisionOnlyInitialiser::reset() { reference_.reset(); }

VisionOnlyStep VisionOnlyInitialiser::process(
    TimestampNs t_ns, const std::map<std::uint64_t, Eigen::Vector3d>& bearings,
    const std::optional<Eigen::Quaterniond>& q_W_C_hint) {
  VisionOnlyStep step;
  if (!reference_) {
    if (static_cast<int>(bearings.size()) < config_.min_features) return step;
    Pose T_W_C;
    if (q_W_C_hint) T_W_C.q = q_W_C_hint->normalized();
    reference_ = Reference{t_ns, T_W_C, bearings};
    step.T_W_C = T_W_C;
    step.rotation_only = true;
    step.new_reference = true;
    return step;
  }
  const Reference& ref = *reference_;
  std::vector<std::uint64_t> ids;
  Bearings f0, f1;
  for (const auto& [id, f] : bearings) {
    const auto it = ref.bearings.find(id);
    if (it == ref.bearings.end()) continue;
    ids.push_back(id);
    f0.push_back(it->second);
    f1.push_back(f);
  }
  const RotationResult rot = rotation_ransac(f0, f1, config_.ransac);
  if (!rot.ok || static_cast<int>(rot.inliers.size()) < config_.min_rotation_inliers) {
    // The reference is out of reach (e.g. the tracks broke at a gap in the images): W is
    // given up and the next frame starts a new one.
    if (static_cast<int>(ids.size()) < config_.min_rotation_inliers) reference_.reset();
    return step;
  }
  const Pose T_W_C_rot{(ref.T_W_C.q * Eigen::Quaterniond(rot.R_1_2)).normalized(), ref.T_W_C.p};

  // A translation shows as flow the best rotation cannot explain: outliers of the
  // rotation fit (points at other depths), or parallax left after removing it. Then the
  // 5-point decides, with its own rotation (a sideways translation partly looks like a
  // rotation, so the rotation-only fit understates the parallax).
  const double parallax = median_parallax_rad(ref.bearings, bearings, rot.R_1_2);
  const double inlier_ratio =
      static_cast<double>(rot.inliers.size()) / static_cast<double>(ids.size());
  if (inlier_ratio < config_.rotation_inlier_ratio ||
      parallax >= 0.25 * config_.min_parallax_rad) {
    const RelativePoseResult rel = relative_pose_ransac(f0, f1, config_.ransac);
    if (rel.ok && rel.median_parallax_rad >= config_.min_parallax_rad &&
        static_cast<int>(rel.inliers.size()) >= config_.min_points) {
      Pose T_0_1 = rel.T_1_2;
      T_0_1.p = T_0_1.p.normalized() * config_.baseline;
      const Pose T_W_C1 = ref.T_W_C * T_0_1;
      VisionOnlyMap map;
      for (int i : rel.inliers) {
        const auto p = triangulate({View{ref.T_W_C, f0[static_cast<std::size_t>(i)]},
                                    View{T_W_C1, f1[static_cast<std::size_t>(i)]}},
                                   config_.triangulation);
        if (p) map.points.emplace_back(ids[static_cast<std::size_t>(i)], *p);
      }
      if (static_cast<int>(map.points.size()) >= config_.min_points) {
        map.t0_ns = ref.t_ns;
        map.t1_ns = t_ns;
        map.T_W_C0 = ref.T_W_C;
        map.T_W_C1 = T_W_C1;
        map.bearings0 = ref.bearings;
        map.bearings1 = bearings;
        step.T_W_C = T_W_C1;
        step.map = std::move(map);
        reference_.reset();
        return step;
      }
    }
  }
  step.T_W_C = T_W_C_rot;
  step.rotation_only = true;
  // Re-reference before the shared features run out, so the rotation chain holds W.
  if (static_cast<int>(ids.size()) < config_.min_features &&
      static_cast<int>(bearings.size()) >= config_.min_features) {
    reference_ = Reference{t_ns, T_W_C_rot, bearings};
    step.new_reference = true;
  }
  return step;
}

}  // namespace geoposed::slam
