#pragma once
// FeatureTracker: the visual front end. Corners detected on a grid, followed from frame
// to frame by pyramidal Lucas-Kanade optical flow with a forward-backward check.
//
// Each feature has an id that is unique for the tracker's lifetime and kept while the
// feature is followed; a lost feature's id is never reused. Detection tops the grid cells
// up to the configured count, away from existing features. Images may be 8-bit grey or
// BGR (converted to grey), of any size the CameraModel has; a frame of another size, an
// empty image or a nearly uniform one (a black frame, a blank wall) yields no features and
// does not throw; such a frame (usable = false) breaks every track: the next usable frame
// only detects, with new ids. Deterministic: the same images in the same order give the
// same features. Geometric outliers are not rejected here (geometry.hpp's RANSAC does).
// Cost: ~4-6 ms CPU per 752x480 or 640x480 frame with 200 features (docs/BENCHMARKS.md).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <opencv2/core/mat.hpp>
#include <vector>

#include "geoposed/core/time.hpp"
#include "geoposed/slam/camera_model.hpp"

namespace geoposed::slam {

/// One tracked image feature.
struct Feature {
  std::uint64_t id = 0;     ///< unique for the tracker's lifetime
  Eigen::Vector2d pixel;    ///< distorted pixel position in this frame
  Eigen::Vector3d bearing;  ///< unit bearing in C (CameraModel::bearing(pixel))
  int age = 0;              ///< frames this feature has been followed (0: detected now)
};

struct FeatureTrackerConfig {
  int max_features = 200;    ///< features kept per frame
  int grid_cols = 8;         ///< detection grid (features spread over the image)
  int grid_rows = 6;
  double min_distance_px = 15;   ///< between features, scaled with image width / 640
  double quality_level = 0.01;   ///< GFTT (Shi-Tomasi) relative corner quality
  int klt_window_px = 21;
  int pyramid_levels = 3;
  double max_fb_error_px = 1.0;  ///< forward-backward check
  /// A frame whose grey-level standard deviation is below this has no features (dark or
  /// blank frames: a tracking gap, not garbage corners).
  double min_image_stddev = 3.0;
};

/// What the tracker gives for one frame.
struct TrackedFrame {
  TimestampNs t_ns = 0;
  std::vector<Feature> features;  ///< tracked ones first (in previous order), then new ones
  int tracked = 0;                ///< followed from the previous frame
  int detected = 0;               ///< newly detected in this frame
  bool usable = true;             ///< false: wrong size, empty or blank image
};

class FeatureTracker {
 public:
  FeatureTracker(CameraModel camera, FeatureTrackerConfig config = {});

  /// Tracks the features of the previous frame into `image` and tops them up.
  /// `R_prev_cur` (rotation of this frame's camera in the previous one's, e.g. from
  /// the IMU) predicts where features move, for fast rotations; optional.
  TrackedFrame track(TimestampNs t_ns, const cv::Mat& image,
                     const std::optional<Eigen::Matrix3d>& R_prev_cur = std::nullopt);

  /// Forgets the previous frame (after a gap): the next frame only detects.
  void reset();

  const CameraModel& camera() const;

 private:
  /// Tops the grid cells up with new corners (goodFeaturesToTrack per cell, masked
  /// around `features`), appending them with fresh ids.
  void detect(const cv::Mat& grey, std::vector<Feature>& features);

  CameraModel camera_;
  FeatureTrackerConfig config_;
  double min_distance_px_ = 0;  ///< config's min_distance_px scaled to this resolution
  std::vector<cv::Mat> previous_pyramid_;  ///< of the previous frame (built once per frame)
  std::vector<cv::Mat> scratch_pyramid_;   ///< buffers the next frame's pyramid reuses
  std::vector<Feature> previous_;
  std::uint64_t next_id_ = 1;
};

}  // namespace geoposed::slam
