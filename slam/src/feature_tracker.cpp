#include "geoposed/slam/feature_tracker.hpp"

#include "grey_image.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>
#include <utility>

namespace geoposed::slam {

FeatureTracker::FeatureTracker(CameraModel camera, FeatureTrackerConfig config)
    : camera_(std::move(camera)), config_(config) {
  config_.max_features = std::max(config_.max_features, 0);
  config_.grid_cols = std::max(config_.grid_cols, 1);
  config_.grid_rows = std::max(config_.grid_rows, 1);
  config_.klt_window_px = std::max(config_.klt_window_px, 5) | 1;  // odd, >= 5
  config_.pyramid_levels = std::clamp(config_.pyramid_levels, 0, 8);
  min_distance_px_ = std::max(1.0, config_.min_distance_px * camera_.width() / 640.0);
}

const CameraModel& FeatureTracker::camera() const { return camera_; }

void FeatureTracker::reset() {
  previous_pyramid_.clear();
  previous_.clear();
}

TrackedFrame FeatureTracker::track(TimestampNs t_ns, const cv::Mat& image,
                                   const std::optional<Eigen::Matrix3d>& R_prev_cur) {
  TrackedFrame out;
  out.t_ns = t_ns;
  cv::Mat grey = to_grey8(image);
  bool usable = !grey.empty() && grey.cols == camera_.width() && grey.rows == camera_.height();
  if (usable) {
    cv::Scalar mean, stddev;
    cv::meanStdDev(grey, mean, stddev);
    usable = stddev[0] >= config_.min_image_stddev;
  }
  if (!usable) {
    // A gap: nothing can be followed through it, so the next frame starts afresh.
    out.usable = false;
    reset();
    return out;
  }

  const cv::Size window(config_.klt_window_px, config_.klt_window_px);
  // Into the buffers of the frame before the previous one (no allocation per frame).
  std::vector<cv::Mat>& pyramid = scratch_pyramid_;
  cv::buildOpticalFlowPyramid(grey, pyramid, window, config_.pyramid_levels);

  std::vector<Feature> features;
  features.reserve(static_cast<std::size_t>(config_.max_features));
  if (!previous_.empty() && !previous_pyramid_.empty()) {
    const std::size_t n = previous_.size();
    std::vector<cv::Point2f> p0(n), p1(n), back;
    for (std::size_t i = 0; i < n; ++i)
      p0[i] = cv::Point2f(static_cast<float>(previous_[i].pixel.x()),
                          static_cast<float>(previous_[i].pixel.y()));
    int flags = 0;
    p1 = p0;
    if (R_prev_cur) {
      // Infinite homography K R^T K^-1, through the lens model: a feature's bearing in the
      // previous camera, rotated into this one and projected, is where it moves when the
      // camera only rotates (the start of the flow search, not a constraint).
      const Eigen::Matrix3d R_cur_prev = R_prev_cur->transpose();
      for (std::size_t i = 0; i < n; ++i) {
        const auto predicted = camera_.project(R_cur_prev * previous_[i].bearing);
        p1[i] = predicted ? cv::Point2f(static_cast<float>(predicted->x()),
                                        static_cast<float>(predicted->y()))
                          : p0[i];
      }
      flags = cv::OPTFLOW_USE_INITIAL_FLOW;
    }
    const std::vector<cv::Point2f> predicted = p1;
    const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01);
    std::vector<unsigned char> status, status_back;
    std::vector<float> error;
    cv::calcOpticalFlowPyrLK(previous_pyramid_, pyramid, p0, p1, status, error, window,
                             config_.pyramid_levels, criteria, flags);
    // Backward from where the forward search ended, started as far from it as the
    // prediction moved the forward start (no help from knowing p0).
    back.resize(n);
    for (std::size_t i = 0; i < n; ++i) back[i] = p1[i] - (predicted[i] - p0[i]);
    cv::calcOpticalFlowPyrLK(pyramid, previous_pyramid_, p1, back, status_back, error, window,
                             config_.pyramid_levels, criteria, cv::OPTFLOW_USE_INITIAL_FLOW);
    const double max_fb2 = config_.max_fb_error_px * config_.max_fb_error_px;
    for (std::size_t i = 0; i < n; ++i) {
      if (!status[i] || !status_back[i]) continue;
      const Eigen::Vector2d pixel(p1[i].x, p1[i].y);
      const double dx = back[i].x - p0[i].x, dy = back[i].y - p0[i].y;
      if (!(dx * dx + dy * dy <= max_fb2) || !camera_.in_image(pixel, 1.0)) continue;
      Feature f = previous_[i];
      f.pixel = pixel;
      f.age += 1;
      features.push_back(f);
    }
  }
  out.tracked = static_cast<int>(features.size());
  detect(grey, features);
  out.detected = static_cast<int>(features.size()) - out.tracked;

  std::vector<Eigen::Vector2d> pixels(features.size());
  for (std::size_t i = 0; i < features.size(); ++i) pixels[i] = features[i].pixel;
  const auto bearings = camera_.bearings(pixels);
  for (std::size_t i = 0; i < features.size(); ++i) features[i].bearing = bearings[i];

  out.features = features;
  previous_ = std::move(features);
  std::swap(previous_pyramid_, scratch_pyramid_);
  return out;
}

void FeatureTracker::detect(const cv::Mat& grey, std::vector<Feature>& features) {
  const int cols = config_.grid_cols, rows = config_.grid_rows;
  const int cells = cols * rows;
  int budget = config_.max_features - static_cast<int>(features.size());
  if (budget <= 0) return;
  const int quota = (config_.max_features + cells - 1) / cells;
  const auto cell_of = [&](const Eigen::Vector2d& p) {
    const int c = std::clamp(static_cast<int>(p.x() * cols / grey.cols), 0, cols - 1);
    const int r = std::clamp(static_cast<int>(p.y() * rows / grey.rows), 0, rows - 1);
    return r * cols + c;
  };
  // Where new corners may go: away from existing features and from the border.
  cv::Mat mask(grey.size(), CV_8U, cv::Scalar(0));
  const int border = config_.klt_window_px / 2;
  if (grey.cols <= 2 * border || grey.rows <= 2 * border) return;
  mask(cv::Rect(border, border, grey.cols - 2 * border, grey.rows - 2 * border)).setTo(255);
  const int radius = static_cast<int>(std::lround(min_distance_px_));
  std::vector<int> count(static_cast<std::size_t>(cells), 0);
  for (const auto& f : features) {
    ++count[static_cast<std::size_t>(cell_of(f.pixel))];
    cv::circle(mask,
               cv::Point(static_cast<int>(std::lround(f.pixel.x())),
                         static_cast<int>(std::lround(f.pixel.y()))),
               radius, cv::Scalar(0), cv::FILLED);
  }
  // Emptiest cells first (ties in row-major order): the budget goes where features lack.
  std::vector<int> order(static_cast<std::size_t>(cells));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return count[a] < count[b]; });
  std::vector<cv::Point2f> corners;
  for (const int cell : order) {
    const int want = std::min(quota - count[static_cast<std::size_t>(cell)], budget);
    if (want <= 0) continue;
    const int c = cell % cols, r = cell / cols;
    const int x0 = c * grey.cols / cols, x1 = (c + 1) * grey.cols / cols;
    const int y0 = r * grey.rows / rows, y1 = (r + 1) * grey.rows / rows;
    const cv::Rect roi(x0, y0, x1 - x0, y1 - y0);
    if (cv::countNonZero(mask(roi)) == 0) continue;
    cv::goodFeaturesToTrack(grey(roi), corners, want, config_.quality_level, min_distance_px_,
                            mask(roi));
    for (const auto& p : corners) {
      Feature f;
      f.id = next_id_++;
      f.pixel = Eigen::Vector2d(p.x + x0, p.y + y0);
      f.age = 0;
      features.push_back(f);
      cv::circle(mask,
                 cv::Point(static_cast<int>(std::lround(f.pixel.x())),
                           static_cast<int>(std::lround(f.pixel.y()))),
                 radius, cv::Scalar(0), cv::FILLED);
    }
    budget -= static_cast<int>(corners.size());
    if (budget <= 0) break;
  }
}

}  // namespace geoposed::slam
