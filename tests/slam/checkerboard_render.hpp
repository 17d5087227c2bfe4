#pragma once
// Renders a checkerboard through a known camera (pinhole-radtan or pinhole-equi): the
// synthetic views of the calibration tests. Each pixel is the mean of ss x ss sub-pixel
// samples; each sample's ray (OpenCV's iterative undistortion, computed once per camera)
// meets the board plane, and takes the colour of the square it
// hits (rays exact on a 2 px grid, bilinear between). The board: COLSxROWS inner corners at (c * sq, r * sq, 0) in its frame, squares
// out to one square beyond them, then a white quiet zone of one more square, then grey.

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "geoposed/slam/checkerboard_calibrator.hpp"

namespace geoposed::testing {

struct TrueCamera {
  slam::LensModel model = slam::LensModel::kPinholeRadTan;
  cv::Size size{640, 480};
  double fu = 0, fv = 0, pu = 0, pv = 0;
  std::vector<double> d;  ///< 4 coefficients

  cv::Matx33d K() const { return {fu, 0, pu, 0, fv, pv, 0, 0, 1}; }
};

class CheckerboardRenderer {
 public:
  CheckerboardRenderer(const TrueCamera& cam, int cols, int rows, double square_m, int ss = 3)
      : cam_(cam), cols_(cols), rows_(rows), sq_(square_m), ss_(ss) {
    // Exact rays on a grid of kStep px (OpenCV's iterative undistortion to 1e-14), bilinear
    // in between: the ray field is smooth, so the interpolation error stays below 1e-3 px.
    nx_ = static_cast<int>(std::ceil((cam.size.width + 1.0) / kStep)) + 2;
    ny_ = static_cast<int>(std::ceil((cam.size.height + 1.0) / kStep)) + 2;
    std::vector<cv::Point2d> px;
    for (int j = 0; j < ny_; ++j)
      for (int i = 0; i < nx_; ++i) px.emplace_back(-1.0 + i * kStep, -1.0 + j * kStep);
    const cv::TermCriteria crit(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200, 1e-14);
    if (cam.model == slam::LensModel::kPinholeRadTan)
      cv::undistortPoints(px, grid_, cam.K(), cam.d, cv::noArray(), cv::noArray(), crit);
    else
      cv::fisheye::undistortPoints(px, grid_, cam.K(), cam.d, cv::noArray(), cv::noArray(), crit);
  }

  /// The board seen from pose (rvec, tvec): p_C = R p_B + t. 8-bit grey.
  cv::Mat render(const cv::Vec3d& rvec, const cv::Vec3d& tvec) const {
    cv::Matx33d R;
    cv::Rodrigues(rvec, R);
    const cv::Matx33d Rt = R.t();
    const cv::Vec3d Rt_t = Rt * tvec;
    cv::Mat img(cam_.size, CV_32F);
    for (int v = 0; v < cam_.size.height; ++v)
      for (int u = 0; u < cam_.size.width; ++u) {
        double sum = 0;
        for (int a = 0; a < ss_; ++a)
          for (int b = 0; b < ss_; ++b) {
            const cv::Point2d r = ray(u + (b + 0.5) / ss_ - 0.5, v + (a + 0.5) / ss_ - 0.5);
            sum += shade(Rt * cv::Vec3d(r.x, r.y, 1.0), Rt_t);
          }
        img.at<float>(v, u) = static_cast<float>(sum / (ss_ * ss_));
      }
    return to_8bit(img);
  }

  /// Optics and sensor: a Gaussian blur of `blur_px` and white noise of `noise` grey levels.
  cv::Mat degrade(const cv::Mat& grey, double blur_px, double noise, unsigned seed) const {
    cv::Mat f;
    grey.convertTo(f, CV_32F);
    if (blur_px > 0) cv::GaussianBlur(f, f, cv::Size(0, 0), blur_px);
    std::mt19937 gen(seed);
    std::normal_distribution<float> n(0.0f, static_cast<float>(noise));
    for (int v = 0; v < f.rows; ++v)
      for (int u = 0; u < f.cols; ++u) f.at<float>(v, u) += n(gen);
    return to_8bit(f);
  }

  /// Board poses that keep the whole board and its quiet zone inside the image: centres
  /// spread over the image, depths in [z_min, z_max], tilts up to max_tilt_deg.
  std::vector<std::pair<cv::Vec3d, cv::Vec3d>> poses(int n, double z_min, double z_max,
                                                     double max_tilt_deg, unsigned seed) const {
    std::mt19937 gen(seed);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    std::vector<std::pair<cv::Vec3d, cv::Vec3d>> out;
    const double t = max_tilt_deg * CV_PI / 180;
    const cv::Vec3d centre_B((cols_ - 1) * sq_ / 2, (rows_ - 1) * sq_ / 2, 0);
    for (int tries = 0; static_cast<int>(out.size()) < n && tries < 100000; ++tries) {
      const double u = uni(gen) * cam_.size.width, v = uni(gen) * cam_.size.height;
      const double z = z_min + uni(gen) * (z_max - z_min);
      const cv::Vec3d rvec((2 * uni(gen) - 1) * t, (2 * uni(gen) - 1) * t,
                           (2 * uni(gen) - 1) * 0.5 * t);
      cv::Matx33d R_tilt, R_look;
      cv::Rodrigues(rvec, R_tilt);
      // The board centre on the (undistorted) ray of (u, v), its face turned towards the
      // camera (as a person holds it), then tilted.
      std::vector<cv::Point2d> uv{{u, v}}, n;
      if (cam_.model == slam::LensModel::kPinholeRadTan)
        cv::undistortPoints(uv, n, cam_.K(), cam_.d);
      else
        cv::fisheye::undistortPoints(uv, n, cam_.K(), cam_.d);
      const cv::Vec3d ray = cv::normalize(cv::Vec3d(n[0].x, n[0].y, 1.0));
      const cv::Vec3d axis = cv::Vec3d(0, 0, 1).cross(ray);
      const double s = cv::norm(axis);
      cv::Rodrigues(s > 1e-12 ? cv::Vec3d(axis * (std::asin(std::min(s, 1.0)) / s)) : cv::Vec3d(0, 0, 0), R_look);
      const cv::Matx33d R = R_look * R_tilt;
      const cv::Vec3d c_C = ray * (z / ray[2]);
      const cv::Vec3d tvec = c_C - R * centre_B;
      cv::Vec3d r_BC;
      cv::Rodrigues(R, r_BC);
      if (inside(r_BC, tvec)) out.emplace_back(r_BC, tvec);
    }
    return out;
  }

 private:
  /// The undistorted normalised image point of pixel (x, y), bilinear on the grid.
  cv::Point2d ray(double x, double y) const {
    const double gx = (x + 1.0) / kStep, gy = (y + 1.0) / kStep;
    const int i = static_cast<int>(gx), j = static_cast<int>(gy);
    const double fx = gx - i, fy = gy - j;
    const auto at = [&](int a, int b) { return grid_[static_cast<std::size_t>(b * nx_ + a)]; };
    return (1 - fy) * ((1 - fx) * at(i, j) + fx * at(i + 1, j)) +
           fy * ((1 - fx) * at(i, j + 1) + fx * at(i + 1, j + 1));
  }

  double shade(const cv::Vec3d& Rt_d, const cv::Vec3d& Rt_t) const {
    if (std::abs(Rt_d[2]) < 1e-12) return kGrey;
    const double s = Rt_t[2] / Rt_d[2];
    if (s <= 0) return kGrey;
    const double x = s * Rt_d[0] - Rt_t[0], y = s * Rt_d[1] - Rt_t[1];
    const int i = static_cast<int>(std::floor(x / sq_)), j = static_cast<int>(std::floor(y / sq_));
    if (i >= -1 && i <= cols_ - 1 && j >= -1 && j <= rows_ - 1)
      return ((i + j) & 1) ? kWhite : kBlack;
    if (i >= -2 && i <= cols_ && j >= -2 && j <= rows_) return kWhite;
    return kGrey;
  }

  bool inside(const cv::Vec3d& rvec, const cv::Vec3d& tvec) const {
    std::vector<cv::Point3d> outline;
    const int steps = 20;
    const double x0 = -2 * sq_, x1 = (cols_ + 1) * sq_, y0 = -2 * sq_, y1 = (rows_ + 1) * sq_;
    for (int k = 0; k <= steps; ++k) {
      const double a = static_cast<double>(k) / steps;
      outline.emplace_back(x0 + a * (x1 - x0), y0, 0);
      outline.emplace_back(x0 + a * (x1 - x0), y1, 0);
      outline.emplace_back(x0, y0 + a * (y1 - y0), 0);
      outline.emplace_back(x1, y0 + a * (y1 - y0), 0);
    }
    cv::Matx33d R;
    cv::Rodrigues(rvec, R);
    for (const auto& p : outline) {
      const cv::Vec3d q = R * cv::Vec3d(p.x, p.y, p.z) + tvec;
      if (q[2] < 0.05) return false;
    }
    std::vector<cv::Point2d> img;
    if (cam_.model == slam::LensModel::kPinholeRadTan)
      cv::projectPoints(outline, rvec, tvec, cam_.K(), cam_.d, img);
    else
      cv::fisheye::projectPoints(outline, img, rvec, tvec, cam_.K(), cam_.d);
    for (const auto& q : img)
      if (q.x < 4 || q.y < 4 || q.x > cam_.size.width - 5 || q.y > cam_.size.height - 5) return false;
    return true;
  }

  static cv::Mat to_8bit(const cv::Mat& f) {
    cv::Mat out;
    f.convertTo(out, CV_8U);  // rounds and saturates
    return out;
  }

  static constexpr double kBlack = 30, kWhite = 220, kGrey = 120;
  TrueCamera cam_;
  int cols_, rows_;
  double sq_;
  int ss_;
  static constexpr double kStep = 2.0;
  int nx_ = 0, ny_ = 0;
  std::vector<cv::Point2d> grid_;
};

}  // namespace geoposed::testing
