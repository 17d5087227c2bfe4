#pragma once
// CheckerboardCalibrator: camera intrinsics from views of a planar checkerboard
// (`geoposed calibrate camera`; docs/slam.md, "Camera calibration").
//
// A plain deterministic object: add_view() detects the board in one grey image (OpenCV
// findChessboardCorners with cornerSubPix refinement) and keeps its corners, or records
// why the view is rejected; calibrate() fits the lens model (cv::calibrateCamera with 4
// radtan coefficients k1 k2 p1 p2, or cv::fisheye::calibrate for equidistant k1..k4),
// then rejects views whose own reprojection RMS is an outlier (the rule at
// kOutlierFactor / kOutlierFloorPx) and fits again without them; a rejected view that the
// new fit explains after all (its pose fitted to the new intrinsics by PnP: the solver's
// first pose for it was a local minimum) is taken back once. No files, no threads:
// the command reads the images and writes the camchain.
//
// Invariants: every view passed to add_view() ends up in exactly one of
// CalibrationResult::views' used or rejected entries, in the order added; a result
// exists only with at least kMinViews used views of one image size.

#include <opencv2/core.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "geoposed/core/calibration.hpp"

namespace geoposed::slam {

/// A checkerboard: inner corners per row (cols) and per column (rows), square side [m].
struct CheckerboardSpec {
  int cols = 0, rows = 0;
  double square_m = 0.0;
};

/// "COLSxROWS" (inner corners, e.g. "9x6"; both 2..100) or nullopt.
std::optional<std::pair<int, int>> parse_board_size(std::string_view text);

/// The lens models it fits, by their Kalibr names: pinhole-radtan, pinhole-equi.
enum class LensModel { kPinholeRadTan, kPinholeEqui };
std::optional<LensModel> parse_lens_model(std::string_view name);
std::string to_string(LensModel model);

/// A calibration that cannot be done (too few usable views, the solver failed).
class CalibrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct CalibrationView {
  std::string name;              ///< as given to add_view (the file name)
  bool used = false;             ///< in the final fit
  std::string rejected_because;  ///< empty when used
  /// This view's reprojection RMS under the final fit (an outlier: with its pose fitted
  /// to the final intrinsics); 0 without a board.
  double rms_px = 0.0;
  std::vector<cv::Point2f> corners;  ///< detected inner corners, row by row (empty: none)
};

struct CalibrationResult {
  CameraCalibration camera;  ///< intrinsics, distortion, resolution; T_cam_imu identity
  double rms_px = 0.0;       ///< overall reprojection RMS of the used views' corners
  /// 1-sigma uncertainty of fu fv pu pv [px] and of the 4 distortion coefficients, from the
  /// fit's Jacobian and its residual variance (the Schur complement of the views' poses).
  std::vector<double> intrinsics_sigma, distortion_sigma;
  std::vector<CalibrationView> views;  ///< every view added, in order
  int views_used = 0;
  int outlier_rounds = 0;  ///< refits after the first (outliers dropped or re-admitted)
};

class CheckerboardCalibrator {
 public:
  /// A view is an outlier when its RMS exceeds kOutlierFactor x the median view RMS and
  /// kOutlierFloorPx (a floor, so that a set of uniformly sharp views loses none).
  static constexpr double kOutlierFactor = 3.0;
  static constexpr double kOutlierFloorPx = 0.5;
  static constexpr int kMaxOutlierRounds = 4;  ///< refits after the first
  /// Fewest views a fit uses (each view gives 6 pose unknowns; 4 views keep it well
  /// over-determined for 8 intrinsics at any board of at least 2x2 corners).
  static constexpr int kMinViews = 4;

  /// Throws std::invalid_argument for a board under 2x2 corners or a square <= 0.
  CheckerboardCalibrator(const CheckerboardSpec& board, LensModel model);

  /// Detects the board in `grey` (8-bit, one channel) and keeps the view. A view where
  /// the board is not found, or whose size differs from the first view's, is kept as
  /// rejected with the reason. Returns whether the board was found and kept.
  bool add_view(const std::string& name, const cv::Mat& grey);

  /// Fits the model to the kept views. Throws CalibrationError (naming the counts and
  /// the rejected views) when fewer than kMinViews views have the board.
  CalibrationResult calibrate() const;

  /// The board's inner corners in its own frame (z = 0), row by row, [m].
  std::vector<cv::Point3f> board_points() const;

 private:
  CheckerboardSpec board_;
  LensModel model_;
  cv::Size image_size_;
  std::vector<CalibrationView> views_;
};

}  // namespace geoposed::slam
