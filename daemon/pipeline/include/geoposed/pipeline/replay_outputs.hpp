#pragma once
// ReplayOutputs: the PoseSink that writes a replay's result files (../shared/spec/cli.md):
// filter.tum + filter_cov.csv + filter_state.csv, camera.tum, gnss.tum (keyframes.tum and
// summary.json are written by the replay runner), and filter_position.csv: the body's
// position and velocity from GNSS alone before the filter is initialised (filter.tum holds
// full poses T_W_B only, as the spec says; docs/fusion.md, "No silent gaps").
//
// The files are opened at the start and written as rows come, through one ReorderBuffer
// per file: GNSS fix poses are produced late (up to the estimator's history), so each
// row waits until it is `reorder_window` behind the newest row of its file. Every file is
// time-ordered (equal times in production order), byte for byte what sorting all rows at
// the end gives, while memory holds one window of rows, not the session.
//
// With SLAM (`camera_from_slam`), the camera rows come from the SlamStage instead (it is a
// SlamSink too) and there are two camera files:
//  - camera_live.tum: what a live client got, causally: each frame's SLAM pose as SLAM
//    reported it where SLAM tracked the frame, the filter's elsewhere (streamed);
//  - camera.tum: the final estimate of each frame (../shared/spec/cli.md): a keyframe's
//    final (bundle-adjusted) pose for a frame that became one; for another tracked frame
//    its pose relative to the newest keyframe at its time, T_KF_C, composed with that
//    keyframe's final pose; the filter's pose where SLAM did not track.
//    Written at finish(); it holds one small row per frame until then.
// Then on_camera_pose writes nothing, and on_slam_frame / on_keyframe may be called on
// another thread than the PoseSink calls (they touch only the camera files' state).

#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "geoposed/pipeline/fusion_stage.hpp"
#include "geoposed/pipeline/reorder_buffer.hpp"
#include "geoposed/pipeline/slam_stage.hpp"

namespace geoposed::pipeline {

class ReplayOutputs : public PoseSink, public SlamSink {
 public:
  /// Creates `dir` if needed and opens the files below it. `reorder_window`: how late a
  /// row may come (output_reorder_window_ns). Throws InputError on failure.
  ReplayOutputs(const std::filesystem::path& dir, DurationNs reorder_window,
                bool camera_from_slam = false);

  void on_filter_pose(const PoseEstimate& body, const fusion::FilterState& state) override;
  void on_camera_pose(const CameraFrame& frame, const PoseEstimate& camera) override;
  void on_gnss_fix(const GnssFix& fix, const std::optional<Eigen::Vector3d>& p_W_antenna) override;
  void on_slam_frame(const CameraFrame& frame, const PoseEstimate& filter_camera,
                     const std::optional<PoseEstimate>& slam_camera) override;
  /// Keeps each keyframe's latest pose (keyframes.tum itself is written by the runner).
  void on_keyframe(const PoseEstimate& keyframe) override;
  /// filter_position.csv (rows come in fix order, i.e. time order: written at once).
  void on_position_estimate(const PoseEstimate& body) override;

  /// End of input: writes the rows still held and closes the files. Throws InputError
  /// when a write failed.
  void finish();

  std::size_t filter_rows() const { return filter_rows_; }
  std::size_t camera_rows() const { return camera_rows_; }
  std::size_t camera_rows_from_slam() const { return camera_slam_rows_; }
  /// Rows of camera.tum that carry a keyframe's final pose or are re-anchored on one
  /// (after finish()).
  std::size_t camera_rows_reanchored() const { return camera_reanchored_rows_; }
  std::size_t gnss_rows() const { return gnss_rows_; }
  std::size_t position_rows() const { return position_rows_; }
  /// Rows that came later than the window (written out of time order), all files.
  std::uint64_t late_rows() const;
  /// The most rows held at once by any one file's buffer.
  std::size_t max_held_rows() const;

 private:
  struct FilterRow {
    Pose pose;
    fusion::FilterState state;
  };
  /// One output file; `name` for messages.
  struct File {
    std::filesystem::path path;
    std::ofstream out;
    void open(const std::filesystem::path& p);
    void check();  ///< throws InputError naming the file when a write failed
  };
  void write_filter_row(TimestampNs t, const FilterRow& row);
  void write_final_camera();

  /// One frame of camera.tum until finish(): the pose it was reported with and, for a
  /// SLAM pose, the keyframe (by its time) it is expressed against.
  struct CameraRow {
    TimestampNs t_ns = 0;
    Pose T_W_C;                            ///< as reported (SLAM or filter)
    std::optional<TimestampNs> keyframe_t; ///< the newest keyframe when SLAM tracked
    Pose T_KF_C;                           ///< T_W_KF(at that time)^-1 * T_W_C
  };
  std::vector<CameraRow> camera_final_rows_;
  std::map<TimestampNs, Pose> keyframe_pose_;  ///< latest T_W_C per keyframe (by time)
  std::filesystem::path camera_final_path_;

  File filter_tum_, filter_cov_, filter_state_, camera_tum_, gnss_tum_, filter_position_;  // camera_tum_: camera_live.tum with SLAM
  ReorderBuffer<FilterRow> filter_;
  ReorderBuffer<Pose> camera_, gnss_;
  bool camera_from_slam_ = false;
  std::size_t filter_rows_ = 0, camera_rows_ = 0, gnss_rows_ = 0, camera_slam_rows_ = 0;
  std::size_t camera_reanchored_rows_ = 0, position_rows_ = 0;
  std::string line_;  // scratch
};

}  // namespace geoposed::pipeline
