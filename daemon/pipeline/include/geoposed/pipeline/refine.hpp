#pragma once
// `geoposed refine SESSION --out DIR`: the offline, bundle-adjusted reference of a whole
// session (issue 13; docs/refine.md).
//
//   1. the filter, as replay runs it (FusionStage over the merged session, one thread):
//      each camera frame's filter camera pose T_W_C with covariance (the priors) and
//      every GNSS fix with a position (antenna in W, covariance)
//   2. every frame's image (SlamStage's checks: missing, unreadable, wrong size: a gap)
//      tracked by slam::Refiner, then Refiner::solve(): one global bundle adjustment
//   3. the files: reference.tum, points.ply, covariance.csv, refine.json
//
// Runs on the calling thread; deterministic: the same session gives the same files
// (refine.json's wall times aside).

#include <filesystem>
#include <functional>
#include <string>

#include "geoposed/core/error.hpp"

namespace geoposed::pipeline {

struct RefineOptions {
  std::filesystem::path session;
  std::filesystem::path out;
  /// Progress for a command's progress line: the step ("filter", "tracking",
  /// "bundle adjustment", ...), frames done and total of the tracking step (0, 0 else).
  std::function<void(const std::string& step, std::size_t done, std::size_t total)> progress;
  std::function<void(const std::string&)> warn;
  /// Covariance of every n-th registered frame (0: none).
  int covariance_stride = 1;
};

struct RefineSummary {
  std::size_t frames = 0, frames_registered = 0, points = 0;
  double reprojection_rms_px = 0;
  double wall_time_s = 0;
};

/// Runs the refinement and writes the files below options.out (created). Throws
/// InputError naming the file for a session that cannot be refined: unreadable or empty,
/// without a cam0 stream or calibration, without GNSS (no anchors and no priors: a
/// vision-only refinement is not implemented), or whose filter never gave a frame a pose.
RefineSummary run_refine(const RefineOptions& options);

}  // namespace geoposed::pipeline
