#include "geoposed/slam/checkerboard_calibrator.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace geoposed::slam {
namespace {

/// Half side of cornerSubPix's search window: OpenCV's sample uses 11 px; a board seen
/// small gets less, so that the window never reaches the neighbouring corners.
int subpix_half_window(const std::vector<cv::Point2f>& c, int cols, int rows) {
  double spacing = 1e9;
  for (int r = 0; r < rows; ++r)
    for (int k = 0; k < cols; ++k) {
      const cv::Point2f& p = c[static_cast<std::size_t>(r * cols + k)];
      if (k + 1 < cols) spacing = std::min(spacing, cv::norm(p - c[static_cast<std::size_t>(r * cols + k + 1)]));
      if (r + 1 < rows) spacing = std::min(spacing, cv::norm(p - c[static_cast<std::size_t>((r + 1) * cols + k)]));
    }
  return std::clamp(static_cast<int>(0.4 * spacing), 2, 11);
}

struct Fit {
  cv::Mat K, D;  // D: 4 coefficients (radtan k1 k2 p1 p2, or equidistant k1..k4)
  std::vector<cv::Mat> rvecs, tvecs;
};

/// Projects a view's board points; `jacobian` (2n x 14: 8 intrinsics fu fv pu pv d0..d3,
/// then 6 pose: rvec, tvec) when asked.
std::vector<cv::Point2f> project(LensModel model, const std::vector<cv::Point3f>& obj,
                                 const Fit& f, std::size_t view, Eigen::MatrixXd* jacobian) {
  std::vector<cv::Point2f> img;
  cv::Mat J;
  if (model == LensModel::kPinholeRadTan) {
    cv::Mat D5 = cv::Mat::zeros(1, 5, CV_64F);
    for (int i = 0; i < 4; ++i) D5.at<double>(i) = f.D.at<double>(i);
    // columns: rvec 3, tvec 3, f 2, c 2, dist 5
    cv::projectPoints(obj, f.rvecs[view], f.tvecs[view], f.K, D5, img,
                      J);
    if (jacobian) {
      jacobian->resize(J.rows, 14);
      for (int r = 0; r < J.rows; ++r) {
        for (int c = 0; c < 8; ++c) (*jacobian)(r, c) = J.at<double>(r, 6 + c);
        for (int c = 0; c < 6; ++c) (*jacobian)(r, 8 + c) = J.at<double>(r, c);
      }
    }
  } else {
    // columns: f 2, c 2, k 4, om 3, T 3, alpha 1
    cv::fisheye::projectPoints(obj, img, f.rvecs[view], f.tvecs[view], f.K, f.D, 0.0,
                               J);
    if (jacobian) {
      jacobian->resize(J.rows, 14);
      for (int r = 0; r < J.rows; ++r)
        for (int c = 0; c < 14; ++c) (*jacobian)(r, c) = J.at<double>(r, c);
    }
  }
  return img;
}

double sum_sq(const std::vector<cv::Point2f>& a, const std::vector<cv::Point2f>& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double dx = a[i].x - b[i].x, dy = a[i].y - b[i].y;
    s += dx * dx + dy * dy;
  }
  return s;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

std::optional<std::pair<int, int>> parse_board_size(std::string_view text) {
  const std::size_t x = text.find_first_of("xX");
  if (x == std::string_view::npos) return std::nullopt;
  int cols = 0, rows = 0;
  const auto whole = [](std::string_view s, int& v) {
    const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    return !s.empty() && r.ec == std::errc{} && r.ptr == s.data() + s.size();
  };
  if (!whole(text.substr(0, x), cols) || !whole(text.substr(x + 1), rows)) return std::nullopt;
  if (cols < 2 || rows < 2 || cols > 100 || rows > 100) return std::nullopt;
  return std::make_pair(cols, rows);
}

std::optional<LensModel> parse_lens_model(std::string_view name) {
  if (name == "pinhole-radtan") return LensModel::kPinholeRadTan;
  if (name == "pinhole-equi") return LensModel::kPinholeEqui;
  return std::nullopt;
}

std::string to_string(LensModel model) {
  return model == LensModel::kPinholeRadTan ? "pinhole-radtan" : "pinhole-equi";
}

CheckerboardCalibrator::CheckerboardCalibrator(const CheckerboardSpec& board, LensModel model)
    : board_(board), model_(model) {
  if (board.cols < 2 || board.rows < 2)
    throw std::invalid_argument("board: needs at least 2x2 inner corners");
  if (!(board.square_m > 0) || !std::isfinite(board.square_m))
    throw std::invalid_argument("board: the square side must be > 0");
}

std::vector<cv::Point3f> CheckerboardCalibrator::board_points() const {
  std::vector<cv::Point3f> p;
  p.reserve(static_cast<std::size_t>(board_.cols * board_.rows));
  for (int r = 0; r < board_.rows; ++r)
    for (int c = 0; c < board_.cols; ++c)
      p.emplace_back(static_cast<float>(c * board_.square_m), static_cast<float>(r * board_.square_m),
                     0.0f);
  return p;
}

bool CheckerboardCalibrator::add_view(const std::string& name, const cv::Mat& image) {
  CalibrationView v;
  v.name = name;
  cv::Mat grey = image;
  if (image.channels() == 3) cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  if (grey.empty() || grey.type() != CV_8UC1) {
    v.rejected_because = "not an 8-bit grey or colour image";
    views_.push_back(std::move(v));
    return false;
  }
  if (image_size_.empty()) image_size_ = grey.size();
  if (grey.size() != image_size_) {
    v.rejected_because = fmt::format("image size {}x{} differs from the first image's {}x{}",
                                     grey.cols, grey.rows, image_size_.width, image_size_.height);
    views_.push_back(std::move(v));
    return false;
  }
  const cv::Size pattern(board_.cols, board_.rows);
  std::vector<cv::Point2f> corners;
  // OpenCV's classic detector (as its calibration sample) with cornerSubPix; where it finds
  // nothing (a board bent by a wide-angle lens, blur), the sector-based detector, whose
  // corners come refined (cornerSubPix's straight-edge window would bias bent ones).
  if (cv::findChessboardCorners(
          grey, pattern, corners,
          cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK)) {
    const int w = subpix_half_window(corners, board_.cols, board_.rows);
    cv::cornerSubPix(grey, corners, cv::Size(w, w), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 1e-4));
  } else if (!cv::findChessboardCornersSB(
                 grey, pattern, corners,
                 cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY)) {
    v.rejected_because = fmt::format("no {}x{} checkerboard found", board_.cols, board_.rows);
    views_.push_back(std::move(v));
    return false;
  }
  v.corners = std::move(corners);
  views_.push_back(std::move(v));
  return true;
}

CalibrationResult CheckerboardCalibrator::calibrate() const {
  CalibrationResult result;
  result.views = views_;
  std::vector<std::size_t> used;
  for (std::size_t i = 0; i < views_.size(); ++i)
    if (!views_[i].corners.empty()) used.push_back(i);
  const auto too_few = [&](const std::string& what) {
    std::string names;
    for (const CalibrationView& v : result.views)
      if (!v.used && !v.rejected_because.empty())
        names += fmt::format("\n  {}: {}", v.name, v.rejected_because);
    return CalibrationError(fmt::format("{} of {} images usable, need at least {}{}{}", what,
                                        views_.size(), kMinViews,
                                        names.empty() ? "" : "; rejected:", names));
  };
  if (static_cast<int>(used.size()) < kMinViews) throw too_few(std::to_string(used.size()));

  const std::vector<cv::Point3f> obj = board_points();
  // A fit of the views (indices into views_); with `guess`, from its intrinsics.
  const auto fit = [&](const std::vector<std::size_t>& views, const Fit* guess) {
    std::vector<std::vector<cv::Point3f>> object(views.size(), obj);
    std::vector<std::vector<cv::Point2f>> image;
    for (std::size_t i : views) image.push_back(views_[i].corners);
    Fit f;
    f.K = guess ? guess->K.clone() : cv::Mat::eye(3, 3, CV_64F);
    try {
      if (model_ == LensModel::kPinholeRadTan) {
        cv::Mat D5 = cv::Mat::zeros(1, 5, CV_64F);
        if (guess) guess->D.copyTo(D5.colRange(0, 4));
        cv::calibrateCamera(object, image, image_size_, f.K, D5, f.rvecs, f.tvecs,
                            cv::CALIB_FIX_K3 | (guess ? cv::CALIB_USE_INTRINSIC_GUESS : 0));
        f.D = D5.colRange(0, 4).clone();
      } else {
        f.D = guess ? guess->D.clone() : cv::Mat::zeros(1, 4, CV_64F);
        cv::fisheye::calibrate(
            object, image, image_size_, f.K, f.D, f.rvecs, f.tvecs,
            cv::fisheye::CALIB_RECOMPUTE_EXTRINSIC | cv::fisheye::CALIB_FIX_SKEW |
                (guess ? cv::fisheye::CALIB_USE_INTRINSIC_GUESS : 0));
        f.D = f.D.reshape(1, 1);
      }
    } catch (const cv::Exception& e) {
      throw CalibrationError(fmt::format("the {} fit of {} views failed: {}", to_string(model_),
                                         views.size(), e.err));
    }
    if (!cv::checkRange(f.K) || !cv::checkRange(f.D) || !(f.K.at<double>(0, 0) > 0) ||
        !(f.K.at<double>(1, 1) > 0))
      throw CalibrationError(fmt::format("the {} fit of {} views gave no finite camera",
                                         to_string(model_), views.size()));
    // rvecs/tvecs come as one Mat each; keep them as doubles.
    for (auto& m : f.rvecs) m.convertTo(m, CV_64F);
    for (auto& m : f.tvecs) m.convertTo(m, CV_64F);
    return f;
  };
  const auto view_rms = [&](const Fit& f, const std::vector<std::size_t>& views) {
    std::vector<double> rms;
    for (std::size_t k = 0; k < views.size(); ++k) {
      const auto p = project(model_, obj, f, k, nullptr);
      rms.push_back(std::sqrt(sum_sq(p, views_[views[k]].corners) / static_cast<double>(p.size())));
    }
    return rms;
  };
  // The RMS of a view that is not in `f`, with its pose fitted to f's intrinsics (PnP on
  // the undistorted corners).
  const auto pnp_rms = [&](const Fit& f, std::size_t view) {
    const std::vector<cv::Point2f>& c = views_[view].corners;
    std::vector<cv::Point2f> n;
    if (model_ == LensModel::kPinholeRadTan)
      cv::undistortPoints(c, n, f.K, f.D);
    else
      cv::fisheye::undistortPoints(c, n, f.K, f.D);
    Fit one{f.K, f.D, {cv::Mat()}, {cv::Mat()}};
    cv::solvePnP(obj, n, cv::Matx33d::eye(), cv::noArray(), one.rvecs[0], one.tvecs[0]);
    one.rvecs[0].convertTo(one.rvecs[0], CV_64F);
    one.tvecs[0].convertTo(one.tvecs[0], CV_64F);
    const auto p = project(model_, obj, one, 0, nullptr);
    return std::sqrt(sum_sq(p, c) / static_cast<double>(p.size()));
  };

  // Fit, drop the outliers, fit again. When nothing more is dropped, a dropped view whose
  // corners the new fit explains after all (its pose in the first fit was a local minimum
  // of the solver, not its corners wrong) comes back once.
  Fit f = fit(used, nullptr);
  std::vector<std::size_t> outliers;
  std::vector<bool> readmitted(views_.size(), false);
  while (true) {
    const std::vector<double> rms = view_rms(f, used);
    const double med = median(rms);
    const double limit = std::max(kOutlierFactor * med, kOutlierFloorPx);
    if (result.outlier_rounds >= kMaxOutlierRounds) break;
    std::vector<std::size_t> keep, out;
    for (std::size_t k = 0; k < used.size(); ++k) (rms[k] > limit ? out : keep).push_back(used[k]);
    if (!out.empty()) {
      for (std::size_t k = 0; k < used.size(); ++k)
        if (rms[k] > limit)
          result.views[used[k]].rejected_because = fmt::format(
              "outlier: reprojection RMS {:.3f} px > {} x the median {:.3f} px (and > {} px)",
              rms[k], kOutlierFactor, med, kOutlierFloorPx);
      if (static_cast<int>(keep.size()) < kMinViews) throw too_few(std::to_string(keep.size()));
      outliers.insert(outliers.end(), out.begin(), out.end());
      used = keep;
    } else {
      std::vector<std::size_t> back, still;
      for (std::size_t i : outliers)
        (!readmitted[i] && pnp_rms(f, i) <= limit ? back : still).push_back(i);
      if (back.empty()) break;
      for (std::size_t i : back) {
        readmitted[i] = true;
        result.views[i].rejected_because.clear();
        used.push_back(i);
      }
      std::sort(used.begin(), used.end());
      outliers = still;
    }
    f = fit(used, &f);
    ++result.outlier_rounds;
  }
  for (std::size_t i : outliers) result.views[i].rms_px = pnp_rms(f, i);

  // Final figures, and the intrinsics' uncertainty: the normal equations of all corners,
  // with each view's 6 pose unknowns eliminated (Schur complement).
  Eigen::Matrix<double, 8, 8> S = Eigen::Matrix<double, 8, 8>::Zero();
  double total_sq = 0;
  std::size_t points = 0;
  for (std::size_t k = 0; k < used.size(); ++k) {
    Eigen::MatrixXd J;
    const auto p = project(model_, obj, f, k, &J);
    const double sq = sum_sq(p, views_[used[k]].corners);
    total_sq += sq;
    points += p.size();
    CalibrationView& v = result.views[used[k]];
    v.used = true;
    v.rms_px = std::sqrt(sq / static_cast<double>(p.size()));
    const Eigen::MatrixXd Ji = J.leftCols(8), Je = J.rightCols(6);
    const Eigen::Matrix<double, 6, 6> C = Je.transpose() * Je;
    const Eigen::Matrix<double, 8, 6> B = Ji.transpose() * Je;
    S += Ji.transpose() * Ji - B * C.ldlt().solve(B.transpose());
  }
  result.views_used = static_cast<int>(used.size());
  result.rms_px = std::sqrt(total_sq / static_cast<double>(points));
  const double dof = 2.0 * static_cast<double>(points) - 8.0 - 6.0 * static_cast<double>(used.size());
  const double sigma2 = total_sq / std::max(dof, 1.0);
  const Eigen::Matrix<double, 8, 8> cov = sigma2 * S.inverse();
  for (int i = 0; i < 8; ++i)
    (i < 4 ? result.intrinsics_sigma : result.distortion_sigma).push_back(std::sqrt(std::max(cov(i, i), 0.0)));

  CameraCalibration& c = result.camera;
  c.camera_model = "pinhole";
  c.fu = f.K.at<double>(0, 0);
  c.fv = f.K.at<double>(1, 1);
  c.pu = f.K.at<double>(0, 2);
  c.pv = f.K.at<double>(1, 2);
  c.distortion_model =
      model_ == LensModel::kPinholeRadTan ? DistortionModel::kRadTan : DistortionModel::kEquidistant;
  c.distortion_coeffs.assign(f.D.begin<double>(), f.D.end<double>());
  c.width = image_size_.width;
  c.height = image_size_.height;
  return result;
}

}  // namespace geoposed::slam
