#pragma once
// ReplayOutputs: the PoseSink that writes a replay's result files (../shared/spec/cli.md):
// filter.tum + filter_cov.csv + filter_state.csv, camera.tum, gnss.tum (keyframes.tum and
// summary.json are written by the replay runner). Rows are kept until write(), then sorted by time
// (stable: equal times keep their production order), so every file is time-ordered
// even though GNSS fixes are produced late.

#include <deque>
#include <filesystem>
#include <vector>

#include "geoposed/pipeline/fusion_stage.hpp"

namespace geoposed::pipeline {

class ReplayOutputs : public PoseSink {
 public:
  void on_filter_pose(const PoseEstimate& body, const fusion::FilterState& state) override;
  void on_camera_pose(const CameraFrame& frame, const PoseEstimate& camera) override;
  void on_gnss_fix(const GnssFix& fix, const std::optional<Eigen::Vector3d>& p_W_antenna) override;

  /// Writes the files below `dir` (created if needed). Throws InputError on failure.
  void write(const std::filesystem::path& dir) const;

  std::size_t filter_rows() const { return filter_.size(); }
  std::size_t camera_rows() const { return camera_.size(); }
  std::size_t gnss_rows() const { return gnss_.size(); }

 private:
  struct FilterRow {
    StampedPose pose;
    fusion::FilterState state;
  };
  std::deque<FilterRow> filter_;  // a deque: growing never copies the rows (~2 KB each)
  std::vector<StampedPose> camera_;
  std::vector<StampedPose> gnss_;
};

}  // namespace geoposed::pipeline
