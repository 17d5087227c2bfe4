// `geoposed calibrate camera IMAGES... --board COLSxROWS --square M [--model ...] --out FILE`
// (../shared/spec/cli.md): checkerboard calibration of cam0's intrinsics. Reads the images,
// hands them to slam::CheckerboardCalibrator, writes a Kalibr camchain.yaml and prints a
// JSON summary. The calibration itself is the library's (docs/slam.md, "Camera calibration").

#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "cli/conventions.hpp"
#include "commands.hpp"
#include "geoposed/core/camchain.hpp"
#include "geoposed/slam/checkerboard_calibrator.hpp"

namespace geoposed::commands {
namespace {

namespace fs = std::filesystem;
using nlohmann::ordered_json;

constexpr const char* kPrefix = "geoposed calibrate camera";

struct CalibrateOptions {
  std::vector<std::string> images;
  std::string board;
  double square_m = 0.0;
  std::string model = "pinhole-radtan";
  std::string out;
};

int run_calibrate_camera(const CalibrateOptions& o) {
  const auto board = slam::parse_board_size(o.board);
  if (!board) {
    std::cerr << fmt::format(
        "{}: --board: '{}' is not COLSxROWS (inner corners, each 2..100, e.g. 9x6)\n", kPrefix,
        o.board);
    return cli::kUsage;
  }
  const slam::LensModel model = *slam::parse_lens_model(o.model);  // checked by CLI11
  slam::CheckerboardCalibrator calibrator({board->first, board->second, o.square_m}, model);
  for (const std::string& file : o.images) {
    std::error_code ec;
    if (!fs::is_regular_file(file, ec)) {
      std::cerr << fmt::format("{}: {}: no such file\n", kPrefix, file);
      return cli::kFailure;
    }
    cv::Mat grey;
    try {
      grey = cv::imread(file, cv::IMREAD_GRAYSCALE);
    } catch (const cv::Exception&) {
      grey.release();
    }
    if (grey.empty()) {
      std::cerr << fmt::format("{}: {}: cannot be read as an image\n", kPrefix, file);
      return cli::kFailure;
    }
    calibrator.add_view(file, grey);
  }
  slam::CalibrationResult r;
  try {
    r = calibrator.calibrate();
  } catch (const slam::CalibrationError& e) {
    std::cerr << fmt::format("{}: {}\n", kPrefix, e.what());
    return cli::kFailure;
  }
  for (const slam::CalibrationView& v : r.views)
    if (!v.used) std::cerr << fmt::format("{}: rejected {}: {}\n", kPrefix, v.name, v.rejected_because);

  const CameraCalibration& c = r.camera;
  const std::string comment = fmt::format(
      "geoposed calibrate camera: {} ({}x{} board, {} m squares), {} of {} images, RMS {:.4f} px.\n"
      "Intrinsics only: T_cam_imu is the identity, not a calibration of the camera-IMU\n"
      "extrinsics; replace it (e.g. with Kalibr's camchain-imucam.yaml) before use with the IMU.",
      to_string(model), board->first, board->second, o.square_m, r.views_used, r.views.size(),
      r.rms_px);
  {
    std::ofstream f(o.out, std::ios::binary | std::ios::trunc);
    f << camchain_yaml(c, comment);
    f.close();
    if (!f) {
      std::cerr << fmt::format("{}: --out: cannot write '{}'\n", kPrefix, o.out);
      return cli::kFailure;
    }
  }

  ordered_json j;
  j["model"] = to_string(model);
  j["board"] = {{"cols", board->first}, {"rows", board->second}, {"square_m", o.square_m}};
  j["resolution"] = {c.width, c.height};
  j["rms_px"] = r.rms_px;
  j["intrinsics"] = {c.fu, c.fv, c.pu, c.pv};
  j["intrinsics_sigma"] = r.intrinsics_sigma;
  j["distortion_model"] = to_string(c.distortion_model);
  j["distortion_coeffs"] = c.distortion_coeffs;
  j["distortion_sigma"] = r.distortion_sigma;
  j["images_used"] = r.views_used;
  ordered_json rejected = ordered_json::array();
  ordered_json per_image = ordered_json::array();
  for (const slam::CalibrationView& v : r.views) {
    ordered_json e = {{"image", v.name}, {"used", v.used}};
    if (!v.corners.empty()) e["rms_px"] = v.rms_px;
    if (!v.used) {
      rejected.push_back(v.name);
      e["reason"] = v.rejected_because;
    }
    per_image.push_back(e);
  }
  j["images_rejected"] = rejected;
  j["outlier_rounds"] = r.outlier_rounds;
  j["per_image"] = per_image;
  j["out"] = o.out;
  std::cout << j.dump(2) << "\n";
  return cli::kOk;
}

}  // namespace

void register_calibrate(CLI::App& app, int& exit_code) {
  CLI::App* calibrate = app.add_subcommand("calibrate", "Sensor calibration");
  calibrate->require_subcommand(1);
  auto o = std::make_shared<CalibrateOptions>();
  CLI::App* cmd = calibrate->add_subcommand(
      "camera",
      "Camera intrinsics from checkerboard images: writes a Kalibr camchain.yaml (cam0) and "
      "prints a JSON summary (rms_px, images_used, images_rejected, intrinsics)");
  cmd->add_option("IMAGES", o->images, "Images of the checkerboard (any format OpenCV reads)")
      ->required();
  cmd->add_option("--board", o->board,
                  "COLSxROWS: inner corners per row and per column, e.g. 9x6")
      ->required();
  cmd->add_option("--square", o->square_m, "Side of one square [m]")
      ->required()
      ->check(cli::positive_number());
  cmd->add_option("--model", o->model,
                  "pinhole-radtan (k1 k2 p1 p2; cv::calibrateCamera) or pinhole-equi "
                  "(equidistant k1..k4; cv::fisheye::calibrate)")
      ->check(CLI::IsMember({"pinhole-radtan", "pinhole-equi"}))
      ->capture_default_str();
  cmd->add_option("--out", o->out, "The camchain.yaml to write")->required();
  cmd->footer(fmt::format(
      "A view is rejected when the board is not found, its size differs from the first "
      "image's, or its reprojection RMS exceeds {} x the median view's and {} px (then the "
      "fit is repeated without it). At least {} views must remain. T_cam_imu is written as "
      "the identity: this calibrates intrinsics only.\n",
      slam::CheckerboardCalibrator::kOutlierFactor, slam::CheckerboardCalibrator::kOutlierFloorPx,
      slam::CheckerboardCalibrator::kMinViews));
  cmd->callback([o, &exit_code] { exit_code = run_calibrate_camera(*o); });
}

}  // namespace geoposed::commands
