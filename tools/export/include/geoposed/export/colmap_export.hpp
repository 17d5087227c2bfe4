#pragma once
// export_colmap: a session as the inputs of a COLMAP reconstruction (`geoposed export
// colmap SESSION DIR`, ../shared/spec/cli.md): the camera images, cameras.txt in the COLMAP
// camera model of cam0's calibration, the GNSS antenna positions at the frame times as
// position priors for `colmap model_aligner`, and a script that runs COLMAP on them.
//
// Deterministic: the same session gives the same files. The priors are the antenna's
// positions (the camera-antenna lever arm needs the orientation, which the export does
// not estimate): a model_aligner tolerance of a few metres absorbs it.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

#include "geoposed/core/calibration.hpp"
#include "geoposed/core/geodesy.hpp"

namespace geoposed::export_ {

/// The cameras.txt line of one camera: `ID MODEL WIDTH HEIGHT PARAMS...` with MODEL
/// OPENCV (radtan: fx fy cx cy k1 k2 p1 p2), OPENCV_FISHEYE (equidistant: fx fy cx cy
/// k1 k2 k3 k4) or PINHOLE (none: fx fy cx cy); numbers in the shortest exact form.
std::string colmap_camera_line(const CameraCalibration& cam, int camera_id = 1);
/// OPENCV, OPENCV_FISHEYE or PINHOLE for the calibration's distortion model.
std::string colmap_camera_model(const CameraCalibration& cam);

struct ColmapExportResult {
  std::size_t images = 0;             ///< frames copied to DIR/images
  std::size_t images_with_prior = 0;  ///< of them, with a GNSS position prior
  std::size_t gnss_fixes = 0;         ///< 3D fixes with a height, used for the priors
  Geodetic origin;                    ///< of the ENU frame of the priors
  bool origin_from_session = false;   ///< session.yaml's origin; else the first 3D fix
  std::string camera_model;           ///< COLMAP's name
};

/// A frame gets a prior when it lies between two 3D fixes at most this far apart [ns]
/// (linear interpolation; no extrapolation).
inline constexpr std::int64_t kMaxPriorGapNs = 2'000'000'000;

/// Writes DIR/images/<the session's image names>, DIR/cameras.txt, DIR/gnss_priors.txt
/// (`NAME EAST NORTH UP` [m] per frame with a prior, ENU at `origin`: model_aligner's
/// --ref_images_path with --ref_is_gps 0 --alignment_type custom), DIR/origin.txt and
/// DIR/run_colmap.sh. Throws InputError naming the session or file when the session has
/// no cam0 stream, an image is missing, or DIR cannot be written.
ColmapExportResult export_colmap(const std::filesystem::path& session,
                                 const std::filesystem::path& dir);

}  // namespace geoposed::export_
