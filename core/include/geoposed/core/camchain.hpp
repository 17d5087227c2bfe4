#pragma once
// Writing a Kalibr camchain.yaml: the file `geoposed calibrate camera` writes and that the
// configuration's `calibration.camchain` (and session.yaml's `cam0`) read back.

#include <string>

#include "geoposed/core/calibration.hpp"

namespace geoposed {

/// camchain.yaml text with one camera, `cam0`, in Kalibr's keys: camera_model,
/// intrinsics [fu, fv, pu, pv], distortion_model, distortion_coeffs, resolution [w, h],
/// T_cam_imu, timeshift_cam_imu, cam_overlaps, rostopic. Numbers are printed in the
/// shortest form that reads back exactly. `comment` (lines without '#'; may be empty) goes
/// first, each line as a YAML comment.
std::string camchain_yaml(const CameraCalibration& cam0, const std::string& comment = "");

/// The Kalibr camera fields that camchain.yaml and session.yaml both write under `cam0:`
/// (camera_model .. timeshift_cam_imu), each line indented by two spaces; the caller adds
/// the file's own keys (camchain: cam_overlaps, rostopic; session.yaml: rate_hz).
std::string kalibr_camera_fields(const CameraCalibration& cam);

}  // namespace geoposed
