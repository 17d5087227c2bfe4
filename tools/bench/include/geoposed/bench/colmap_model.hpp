#pragma once
// A COLMAP sparse model folder (cameras, images, points3D; text or binary) read as a
// reference trajectory for `geoposed bench --estimate camera.tum --reference MODEL_DIR`:
// the camera pose T_W_C of every registered image, in the model's own frame and scale
// (align with sim3), stamped with the time its file name carries (the session's
// cam0/data/<timestamp_ns>.png).
//
// COLMAP stores each image's world-to-camera transform, q_CW (w first) and t_CW:
// p_C = R_CW p_W + t_CW. So q_WC = q_CW^-1 and the camera centre p_WC = -R_CW^T t_CW.

#include <filesystem>

#include "geoposed/bench/tum_checked.hpp"

namespace geoposed::bench {

/// Reads DIR/images.txt (or images.bin when there is no images.txt) and the cameras file
/// of the same kind. Errors (InputError naming the file and the line, or the record of a
/// binary file): no images file, an image row that does not parse, a non-finite value, a
/// zero quaternion, an image whose CAMERA_ID is not in the cameras file, a camera model
/// COLMAP 3.7 does not have (or a wrong number of its parameters), an image NAME whose
/// stem is not an integer timestamp in nanoseconds, two images with one timestamp, a
/// truncated binary file, no image at all, a camera centre that overflows (not finite).
/// The result is sorted by time; `file` is the images file, `lines` the line of each
/// image (the record number for .bin).
TumTrajectory read_colmap_model(const std::filesystem::path& dir);

}  // namespace geoposed::bench
