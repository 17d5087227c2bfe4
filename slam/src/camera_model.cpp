#include "geoposed/slam/camera_model.hpp"

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>

namespace geoposed::slam {
namespace {

[[noreturn]] void bad(const std::string& field, const std::string& why) {
  throw std::invalid_argument("camera calibration: " + field + ": " + why);
}

void check(const CameraCalibration& c) {
  if (c.camera_model != "pinhole")
    bad("camera_model", "'" + c.camera_model + "' is not supported (only 'pinhole')");
  const auto focal = [](const char* name, double f) {
    if (!std::isfinite(f) || f <= 0)
      bad(std::string("intrinsics.") + name,
          "focal length must be finite and positive, got " + std::to_string(f));
  };
  focal("fu", c.fu);
  focal("fv", c.fv);
  if (!std::isfinite(c.pu)) bad("intrinsics.pu", "principal point is not finite");
  if (!std::isfinite(c.pv)) bad("intrinsics.pv", "principal point is not finite");
  if (c.width <= 0 || c.height <= 0 || c.width > kMaxImageSide || c.height > kMaxImageSide)
    bad("resolution", "must be whole and in 1.." + std::to_string(kMaxImageSide) + ", got [" +
                          std::to_string(c.width) + ", " + std::to_string(c.height) + "]");
  const std::size_t expected = c.distortion_model == DistortionModel::kNone ? 0 : 4;
  if (c.distortion_coeffs.size() != expected)
    bad("distortion_coeffs", to_string(c.distortion_model) + " needs " + std::to_string(expected) +
                                 " coefficients, got " +
                                 std::to_string(c.distortion_coeffs.size()));
  for (std::size_t i = 0; i < c.distortion_coeffs.size(); ++i)
    if (!std::isfinite(c.distortion_coeffs[i]))
      bad("distortion_coeffs[" + std::to_string(i) + "]", "is not finite");
}

/// d(r_distorted)/dr along a ray of normalised radius r (radtan: radial part only;
/// equidistant: r = tan(theta)). Projection is one-to-one while this stays positive.
double radial_slope(const CameraCalibration& c, double r) {
  const auto& k = c.distortion_coeffs;
  if (c.distortion_model == DistortionModel::kRadTan) {
    const double r2 = r * r;
    return 1 + 3 * k[0] * r2 + 5 * k[1] * r2 * r2;
  }
  if (c.distortion_model == DistortionModel::kEquidistant) {
    const double t = std::atan(r), t2 = t * t;
    // d(theta_d)/d(theta), theta_d = t (1 + k1 t^2 + k2 t^4 + k3 t^6 + k4 t^8)
    return 1 + 3 * k[0] * t2 + 5 * k[1] * t2 * t2 + 7 * k[2] * t2 * t2 * t2 +
           9 * k[3] * t2 * t2 * t2 * t2;
  }
  return 1;
}

cv::Matx33d camera_matrix(const CameraCalibration& c) {
  return {c.fu, 0, c.pu, 0, c.fv, c.pv, 0, 0, 1};
}

}  // namespace

CameraModel::CameraModel(const CameraCalibration& calibration) : calibration_(calibration) {
  check(calibration_);
  // The largest normalised radius up to which the lens model is one-to-one (a polynomial
  // that bends back would map points far outside the view into the image).
  max_radius_ = 1e3;
  for (double r = 0.01; r < 1e3; r *= 1.01)
    if (radial_slope(calibration_, r) <= 0) {
      max_radius_ = r / 1.01;
      break;
    }
  // Equidistant: theta_d(theta) one-to-one on [0, max_theta_] (may pass 90 degrees).
  max_theta_ = M_PI;
  if (calibration_.distortion_model == DistortionModel::kEquidistant) {
    const auto& k = calibration_.distortion_coeffs;
    for (double t = 0.001; t < M_PI; t += 0.001) {
      const double t2 = t * t;
      if (1 + t2 * (3 * k[0] + t2 * (5 * k[1] + t2 * (7 * k[2] + t2 * 9 * k[3]))) <= 0) {
        max_theta_ = t - 0.001;
        break;
      }
    }
    max_radius_ = max_theta_ < M_PI / 2 ? std::tan(max_theta_) : INFINITY;
  }
  if (max_radius_ < 0.05) bad("distortion_coeffs", "the lens model folds back near the centre");
}

int CameraModel::width() const { return calibration_.width; }
int CameraModel::height() const { return calibration_.height; }
double CameraModel::focal_px() const { return 0.5 * (calibration_.fu + calibration_.fv); }
const CameraCalibration& CameraModel::calibration() const { return calibration_; }

Eigen::Vector3d CameraModel::bearing(const Eigen::Vector2d& pixel) const {
  return bearings({pixel}).front();
}

std::vector<Eigen::Vector3d> CameraModel::bearings(
    const std::vector<Eigen::Vector2d>& pixels) const {
  std::vector<Eigen::Vector3d> out(pixels.size());
  if (pixels.empty()) return out;
  const auto& c = calibration_;
  std::vector<cv::Point2d> in(pixels.size()), xy;
  for (std::size_t i = 0; i < pixels.size(); ++i) in[i] = {pixels[i].x(), pixels[i].y()};
  const cv::Matx33d K = camera_matrix(c);
  switch (c.distortion_model) {
    case DistortionModel::kNone:
      xy.resize(in.size());
      for (std::size_t i = 0; i < in.size(); ++i)
        xy[i] = {(in[i].x - c.pu) / c.fu, (in[i].y - c.pv) / c.fv};
      break;
    case DistortionModel::kRadTan:
      // Iterated to convergence (the default 5 iterations leave ~0.1 px at the corners of
      // strong lenses such as EuRoC's).
      cv::undistortPoints(
          in, xy, K, c.distortion_coeffs, cv::noArray(), cv::noArray(),
          cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-12));
      break;
    case DistortionModel::kEquidistant: {
      // Closed form instead of cv::fisheye::undistortPoints, which returns x/z and so cannot
      // represent the rays beyond 90 degrees that a fisheye's corners see: invert
      // theta_d = theta (1 + k1 theta^2 + ... + k4 theta^8) by Newton, then the ray at
      // angle theta from the axis.
      const auto& k = c.distortion_coeffs;
      for (std::size_t i = 0; i < in.size(); ++i) {
        const double xd = (in[i].x - c.pu) / c.fu, yd = (in[i].y - c.pv) / c.fv;
        const double theta_d = std::hypot(xd, yd);
        if (!(theta_d > 1e-12)) {  // the centre (or NaN: propagates)
          out[i] = theta_d == theta_d ? Eigen::Vector3d(xd, yd, 1).normalized()
                                      : Eigen::Vector3d::Constant(std::nan(""));
          continue;
        }
        double theta = std::min(theta_d, max_theta_);
        for (int it = 0; it < 30; ++it) {
          const double t2 = theta * theta;
          const double f =
              theta * (1 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3])))) - theta_d;
          const double df = 1 + t2 * (3 * k[0] + t2 * (5 * k[1] + t2 * (7 * k[2] + t2 * 9 * k[3])));
          const double step = f / df;
          theta = std::clamp(theta - step, 0.0, max_theta_);
          if (std::abs(step) < 1e-14) break;
        }
        const double s = std::sin(theta) / theta_d;
        out[i] = Eigen::Vector3d(xd * s, yd * s, std::cos(theta));
      }
      return out;
    }
  }
  for (std::size_t i = 0; i < xy.size(); ++i)
    out[i] = Eigen::Vector3d(xy[i].x, xy[i].y, 1.0).normalized();
  return out;
}

std::optional<Eigen::Vector2d> CameraModel::project(const Eigen::Vector3d& p_C,
                                                    double margin_px) const {
  if (!(p_C.z() > 0) || !p_C.allFinite()) return std::nullopt;
  const auto& c = calibration_;
  const double x = p_C.x() / p_C.z(), y = p_C.y() / p_C.z();
  const double r2 = x * x + y * y;
  if (r2 > max_radius_ * max_radius_) return std::nullopt;
  // Closed forms of cv::projectPoints / cv::fisheye::projectPoints (tests compare them).
  double xd = x, yd = y;
  const auto& k = c.distortion_coeffs;
  if (c.distortion_model == DistortionModel::kRadTan) {
    const double radial = 1 + k[0] * r2 + k[1] * r2 * r2;
    xd = x * radial + 2 * k[2] * x * y + k[3] * (r2 + 2 * x * x);
    yd = y * radial + k[2] * (r2 + 2 * y * y) + 2 * k[3] * x * y;
  } else if (c.distortion_model == DistortionModel::kEquidistant) {
    const double r = std::sqrt(r2);
    if (r > 1e-12) {
      const double t = std::atan(r), t2 = t * t;
      const double td = t * (1 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3]))));
      xd = x * td / r;
      yd = y * td / r;
    }
  }
  const Eigen::Vector2d pixel(c.fu * xd + c.pu, c.fv * yd + c.pv);
  if (!in_image(pixel, margin_px)) return std::nullopt;
  return pixel;
}

bool CameraModel::in_image(const Eigen::Vector2d& pixel, double margin_px) const {
  return pixel.x() >= margin_px && pixel.y() >= margin_px &&
         pixel.x() <= calibration_.width - 1 - margin_px &&
         pixel.y() <= calibration_.height - 1 - margin_px;
}

}  // namespace geoposed::slam
