#pragma once
// LoopCloser: recognises that a new keyframe sees a place an old keyframe of the same map
// saw, and says which map points are the same (ORB-SLAM's loop-closing stage, as a plain
// deterministic object; VisualSlam calls it after each keyframe and runs the global
// bundle adjustment on what it merged; docs/slam.md "Loop closure").
//
//   candidates: old keyframes (>= min_age_ns older, sharing no map point with the new one)
//               whose position is within search_radius_m + search_sigmas * sigma (the two
//               priors' position covariances) of the new keyframe's, and whose optical
//               axis is within max_view_angle_rad of its: nearest first
//   verify:     the new keyframe's feature descriptors against the map points of the
//               candidate and its neighbours (Hamming, ratio test, mutual best), then
//               P3P RANSAC (geometry.hpp) on those 2D-3D matches: >= min_inliers, and
//               the verified pose within the search radius / max_correction_rad of the
//               new keyframe's estimate
//   merge:      each inlier's old point takes the new feature's id (its old observations
//               move to that id): the map then sees one point where it had two, and the
//               tracker keeps following it
//
// Keyframes need descriptors (Keyframe::descriptors, keyframe_descriptors.hpp); those
// without take no part. Invariants kept: SlamMap's (every observation a point lists is a
// keyframe holding its id in `bearings`).

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "geoposed/core/pose.hpp"
#include "geoposed/core/time.hpp"
#include "geoposed/slam/geometry.hpp"
#include "geoposed/slam/slam_map.hpp"

namespace geoposed::slam {

struct LoopCloserConfig {
  bool enabled = true;
  /// Candidates are at least this much older than the new keyframe (not the local window).
  DurationNs min_age_ns = 20 * kNanosecondsPerSecond;
  /// After a closure, none for this long (the next keyframes see the merged points anyway).
  DurationNs min_interval_ns = 5 * kNanosecondsPerSecond;
  int max_retired_maps = 8;  ///< archived maps kept (the newest)
  /// Position search: radius [m] plus this many sigmas of the two keyframes' priors
  /// (sqrt of the sum of the traces of their position covariances).
  double search_radius_m = 4.0;
  double search_sigmas = 3.0;
  /// Angle between the optical axes.
  double max_view_angle_rad = 30.0 * 3.14159265358979 / 180.0;
  int max_candidates = 3;       ///< nearest first
  int neighbour_keyframes = 2;  ///< the candidate's neighbours (each side) lend their points
  int max_hamming = 64;         ///< of 256 bits
  double ratio = 0.8;           ///< best / second best distance
  int min_matches = 20;         ///< descriptor matches to run RANSAC
  int min_inliers = 20;         ///< P3P RANSAC inliers to accept
  double max_correction_rad = 10.0 * 3.14159265358979 / 180.0;
  /// A loop with a retired map becomes a pose prior on the new keyframe (its verified
  /// pose) with these standard deviations.
  double retired_prior_sigma_m = 0.10;
  double retired_prior_sigma_rad = 0.3 * 3.14159265358979 / 180.0;
};

/// A verified loop: keyframe `current` sees the points of keyframe `old` (and neighbours).
struct LoopClosure {
  std::uint64_t current_keyframe = 0;
  std::uint64_t old_keyframe = 0;
  /// The old keyframe is in a retired map (archive(): before a map reset), not the
  /// current one: its points cannot be merged; the verified pose is the constraint.
  bool retired_map = false;
  /// The current keyframe's pose from P3P RANSAC against the old points.
  Pose T_W_C_verified;
  int matches = 0;  ///< descriptor matches
  /// The inliers: (feature id in the current keyframe, old map point id), by feature id.
  std::vector<std::pair<std::uint64_t, std::uint64_t>> merges;
};

/// What verify() found: the loop, or why the candidate was rejected.
struct LoopVerification {
  std::optional<LoopClosure> loop;
  int matches = 0;  ///< mutual descriptor matches
  int inliers = 0;  ///< P3P RANSAC inliers (0 when RANSAC did not run or failed)
  /// Empty when verified; else "no descriptors", "too few matches", "ransac" (failed or
  /// fewer than min_inliers) or "correction" (the verified pose is too far from the estimate).
  std::string rejected;
};

struct LoopCloserStats {
  std::uint64_t candidates_tried = 0;  ///< candidates matched and verified
  std::uint64_t verified = 0;          ///< passed RANSAC verification
  std::uint64_t closed = 0;            ///< merged (VisualSlam then runs a global BA)
  std::uint64_t points_merged = 0;
};

class LoopCloser {
 public:
  explicit LoopCloser(LoopCloserConfig config = {});

  /// The old keyframes worth trying for keyframe `current`, nearest first (at most
  /// max_candidates).
  std::vector<std::uint64_t> candidates(const SlamMap& map, std::uint64_t current) const;
  /// Matches `current` against `old` and verifies the matches; nullopt when rejected.
  LoopVerification verify(const SlamMap& map, std::uint64_t current, std::uint64_t old,
                          const RansacConfig& ransac) const;
  /// Candidates in the current map first, then in the retired maps (nearest first in
  /// each), then verification, until one passes (counted in stats()).
  std::optional<LoopClosure> detect(const SlamMap& map, std::uint64_t current,
                                    const RansacConfig& ransac);
  /// Fuses the loop's points into `map` (see the top of this file); returns how many.
  int merge(SlamMap& map, const LoopClosure& loop);
  /// Keeps a map that VisualSlam retires (a reset after tracking loss) as a place to
  /// recognise: later keyframes of a new map are matched against it too (every map is
  /// in W through the priors, so its points are where a loop would put them).
  void archive(const SlamMap& map);
  /// Counts a retired-map loop as closed (the caller applied its pose constraint).
  void closed_against_retired(const LoopClosure& loop, TimestampNs t_ns);

  const LoopCloserStats& stats() const { return stats_; }
  const LoopCloserConfig& config() const { return config_; }

 private:
  LoopCloserConfig config_;
  LoopVerification verify_in(const SlamMap& old_map, const SlamMap& map, std::uint64_t current,
                             std::uint64_t old, const RansacConfig& ransac) const;
  std::vector<std::uint64_t> candidates_in(const SlamMap& old_map, const SlamMap& map,
                                           std::uint64_t current, bool same_map) const;

  LoopCloserStats stats_;
  std::optional<TimestampNs> last_closure_t_ns_;
  std::vector<SlamMap> retired_;  ///< archived maps, oldest first
};

}  // namespace geoposed::slam
