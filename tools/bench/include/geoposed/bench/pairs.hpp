#pragma once
// `geoposed bench --estimate EST.tum --reference REF.tum`: any two TUM trajectories
// compared as evo does (`evo_ape tum REF EST [-a [-s]]`, `evo_rpe tum REF EST --delta D
// --delta_unit m`), so that the figures can be checked against evo. Exact definitions
// and evo's source they follow: docs/bench.md, "Two TUM files".
//
//   association  evo's sync.associate_trajectories: for each stamp of the shorter
//                trajectory (the estimate when both are as long) the nearest stamp of
//                the other (the earlier on a tie), kept when |dt| <= max_diff.
//   alignment    fitted on the matched positions, estimate onto reference (alignment.hpp;
//                se3/sim3 are Umeyama as evo's geometry.umeyama_alignment).
//   APE          |p_ref_i - p'_est_i| per matched pose; rotation: angle(R_ref_i^T R'_est_i).
//   RPE          pairs (i, j) by travelled path (pairs_by_path);
//                E = (Q_i^-1 Q_j)^-1 (P'_i^-1 P'_j): |trans(E)| [m] and angle(E) [deg].

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "geoposed/bench/alignment.hpp"
#include "geoposed/bench/tum_checked.hpp"
#include "geoposed/core/time.hpp"

namespace geoposed::bench {

/// Matched row indices: ref[k] of the reference with est[k] of the estimate, in time order.
struct MatchedIndices {
  std::vector<std::size_t> ref, est;
};

/// evo's associate_trajectories on stamps sorted strictly increasing. `max_diff_ns` is
/// inclusive (evo: diff <= max_diff).
MatchedIndices match_timestamps(const std::vector<TimestampNs>& ref_stamps,
                                const std::vector<TimestampNs>& est_stamps,
                                DurationNs max_diff_ns);

/// evo's filters.filter_pairs_by_path (consecutive pairs): walking the poses, the path
/// length since the last chosen index accumulates |p_k - p_{k-1}|; an index k is chosen
/// when it reaches `delta_m` (then the count restarts from 0 at k). The pairs are the
/// consecutive chosen indices (k1, k2), (k2, k3), ... Note that index 0 is not chosen
/// (unless delta is 0): the first pair starts where the path first reaches delta.
std::vector<std::pair<std::size_t, std::size_t>> pairs_by_path(
    const std::vector<Eigen::Vector3d>& positions, double delta_m);

/// evo's statistics of an error array (numpy: median of an even count is the mean of the
/// middle two, std with ddof 0, sse the sum of squares). NaN everywhere when empty.
struct PairStats {
  std::size_t count = 0;
  double rmse = 0, mean = 0, median = 0, std = 0, min = 0, max = 0, sse = 0;
};
PairStats pair_stats(std::vector<double> values);

struct PairsOptions {
  AlignmentMethod alignment = AlignmentMethod::kNone;
  DurationNs max_diff_ns = 10'000'000;  ///< evo's default t_max_diff 0.01 s
  std::vector<double> rpe_deltas_m = {1.0};
  /// evo's --pairs_from_reference: choose RPE pairs on the reference's path instead of
  /// the aligned estimate's (evo's default: pairs on the estimate).
  bool pairs_from_reference = false;
};

/// The RPE of one delta.
struct PairsRpe {
  double delta_m = 0;
  std::size_t pairs = 0;
  PairStats translation_m;
  PairStats rotation_deg;
  /// The chosen pairs, indices into PairsReport's matched arrays.
  std::vector<std::pair<std::size_t, std::size_t>> ids;
};

/// The comparison of two trajectories. The per-match arrays (t_ns ... rotation_error_deg)
/// all have `matched` entries, in time order, estimate after alignment.
struct PairsReport {
  PairsOptions options;
  std::filesystem::path estimate_file, reference_file;
  std::size_t estimate_rows = 0, reference_rows = 0, matched = 0;
  Alignment alignment;
  PairStats ape_m;         ///< translation part
  PairStats rotation_deg;  ///< rotation angle
  std::vector<PairsRpe> rpe;
  std::vector<std::string> notes;

  std::vector<TimestampNs> t_ns;  ///< the reference's stamps of the matches
  std::vector<Pose> T_ref, T_est;  ///< T_est aligned
  std::vector<double> ape_error_m, rotation_error_deg;
};

/// Compares `estimate` with `reference`. Throws InputError naming both files when no
/// timestamps match, or when the alignment has too few matches (se3/sim3: 3).
PairsReport evaluate_pairs(const TumTrajectory& estimate, const TumTrajectory& reference,
                           const PairsOptions& options);

}  // namespace geoposed::bench
