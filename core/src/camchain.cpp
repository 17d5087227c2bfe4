#include "geoposed/core/camchain.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <sstream>

namespace geoposed {

std::string camchain_yaml(const CameraCalibration& k, const std::string& comment) {
  std::string y;
  std::istringstream lines(comment);
  for (std::string line; std::getline(lines, line);) y += line.empty() ? "#\n" : "# " + line + "\n";
  y += "cam0:\n" + kalibr_camera_fields(k);
  y += "  cam_overlaps: []\n  rostopic: /cam0/image_raw\n";
  return y;
}

std::string kalibr_camera_fields(const CameraCalibration& k) {
  std::string y = fmt::format("  camera_model: {}\n  intrinsics: [{}, {}, {}, {}]\n",
                              k.camera_model, k.fu, k.fv, k.pu, k.pv);
  y += fmt::format("  distortion_model: {}\n  distortion_coeffs: [{}]\n",
                   to_string(k.distortion_model), fmt::join(k.distortion_coeffs, ", "));
  y += fmt::format("  resolution: [{}, {}]\n  T_cam_imu:\n", k.width, k.height);
  const Eigen::Matrix4d T = k.T_cam_imu.matrix();
  for (int r = 0; r < 4; ++r)
    y += fmt::format("    - [{}, {}, {}, {}]\n", T(r, 0), T(r, 1), T(r, 2), T(r, 3));
  y += fmt::format("  timeshift_cam_imu: {}\n", k.timeshift_cam_imu_s);
  return y;
}

}  // namespace geoposed
