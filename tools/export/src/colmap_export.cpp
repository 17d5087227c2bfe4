#include "geoposed/export/colmap_export.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <fstream>
#include <variant>
#include <vector>

#include "geoposed/core/error.hpp"
#include "geoposed/core/session_reader.hpp"
#include "geoposed/drivers/nmea/epoch_assembler.hpp"

namespace geoposed::export_ {
namespace {

namespace fs = std::filesystem;

void write_text(const fs::path& file, const std::string& text) {
  std::ofstream f(file, std::ios::binary | std::ios::trunc);
  f << text;
  f.close();
  if (!f) throw InputError(file, "cannot be written");
}

struct Fix {
  TimestampNs t_ns;
  Eigen::Vector3d p_W;
};

std::string run_script(const CameraCalibration& cam) {
  const std::vector<double> params = [&] {
    std::vector<double> p{cam.fu, cam.fv, cam.pu, cam.pv};
    p.insert(p.end(), cam.distortion_coeffs.begin(), cam.distortion_coeffs.end());
    return p;
  }();
  return fmt::format(
      R"SH(#!/usr/bin/env bash
# Written by `geoposed export colmap`: COLMAP's sparse reconstruction of images/ with the
# calibrated camera held fixed, then the model aligned to the GNSS priors (ENU metres at the
# origin in origin.txt; the priors are antenna positions, hence the tolerance of a few m).
# SIFT on the CPU (use_gpu 0): COLMAP's GPU SIFT needs an OpenGL display, and without one
# COLMAP 3.8 aborts ("could not connect to display"), as on a headless device or server.
set -euo pipefail
cd "$(dirname "$0")"
colmap feature_extractor --database_path database.db --image_path images \
  --SiftExtraction.use_gpu 0 --ImageReader.single_camera 1 --ImageReader.camera_model {model} \
  --ImageReader.camera_params "{params}"
colmap sequential_matcher --database_path database.db --SiftMatching.use_gpu 0
mkdir -p sparse aligned
colmap mapper --database_path database.db --image_path images --output_path sparse \
  --Mapper.ba_refine_focal_length 0 --Mapper.ba_refine_principal_point 0 \
  --Mapper.ba_refine_extra_params 0
# COLMAP up to 3.8 names the tolerance robust_alignment_max_error, later versions alignment_max_error.
if colmap model_aligner -h 2>&1 | grep -q robust_alignment_max_error; then
  tolerance=(--robust_alignment 1 --robust_alignment_max_error 5)
else
  tolerance=(--alignment_max_error 5)
fi
colmap model_aligner --input_path sparse/0 --output_path aligned \
  --ref_images_path gnss_priors.txt --ref_is_gps 0 --alignment_type custom "${{tolerance[@]}}"
echo "aligned model: $(pwd)/aligned"
)SH",
      fmt::arg("model", colmap_camera_model(cam)), fmt::arg("params", fmt::join(params, ",")));
}

}  // namespace

std::string colmap_camera_model(const CameraCalibration& cam) {
  switch (cam.distortion_model) {
    case DistortionModel::kRadTan:
      return "OPENCV";
    case DistortionModel::kEquidistant:
      return "OPENCV_FISHEYE";
    case DistortionModel::kNone:
      break;
  }
  return "PINHOLE";
}

std::string colmap_camera_line(const CameraCalibration& cam, int camera_id) {
  std::string line = fmt::format("{} {} {} {} {} {} {} {}", camera_id, colmap_camera_model(cam),
                                 cam.width, cam.height, cam.fu, cam.fv, cam.pu, cam.pv);
  for (double d : cam.distortion_coeffs) line += fmt::format(" {}", d);
  return line;
}

ColmapExportResult export_colmap(const fs::path& session, const fs::path& dir) {
  SessionReader::Options options;
  options.include_ground_truth = false;
  SessionReader reader(open_session(session), options);
  const SessionLayout& layout = reader.layout();
  if (!layout.has(StreamId::kCam0) || !layout.metadata.calibration.cam0)
    throw InputError(session, "no cam0 stream: no images to export");
  const CameraCalibration cam = *layout.metadata.calibration.cam0;

  // The fixes as replay makes them (the drivers' EpochAssembler, epochs completed
  // kPipelineIdleCompleteNs after their last sentence on the samples' host times).
  drivers::nmea::EpochAssemblerConfig config;
  config.idle_complete_ns = drivers::nmea::kPipelineIdleCompleteNs;
  drivers::nmea::EpochAssembler assembler(config);
  std::vector<GnssFix> fixes;
  std::vector<CameraFrame> frames;
  while (auto s = reader.next()) {
    if (const auto* n = std::get_if<NmeaSentence>(&*s)) assembler.add_sentence(*n, fixes);
    if (const auto* p = std::get_if<PpsEdge>(&*s)) assembler.add_pps(*p);
    if (const auto* f = std::get_if<CameraFrame>(&*s)) frames.push_back(*f);
    assembler.tick(timestamp_of(*s), fixes);
  }
  assembler.flush(fixes);

  ColmapExportResult r;
  r.camera_model = colmap_camera_model(cam);
  std::vector<const GnssFix*> usable;
  for (const GnssFix& f : fixes)
    if (f.mode == GnssFixMode::k3D && f.height_known) usable.push_back(&f);
  r.gnss_fixes = usable.size();
  if (layout.metadata.origin) {
    r.origin = *layout.metadata.origin;
    r.origin_from_session = true;
  } else if (!usable.empty()) {
    r.origin = usable.front()->position;
  }
  const EnuFrame W(r.origin);
  std::vector<Fix> track;
  for (const GnssFix* f : usable) track.push_back({f->t_ns, W.to_enu(f->position)});

  std::error_code ec;
  fs::create_directories(dir / "images", ec);
  if (ec) throw InputError(dir, "cannot be created: " + ec.message());
  std::string priors;
  const auto shift = static_cast<TimestampNs>(cam.timeshift_cam_imu_s * 1e9);
  std::size_t k = 0;  // track[k].t_ns <= t < track[k + 1].t_ns
  for (const CameraFrame& f : frames) {
    const std::string name = f.image_path.filename().string();
    fs::copy_file(f.image_path, dir / "images" / name, fs::copy_options::overwrite_existing, ec);
    if (ec) throw InputError(f.image_path, "cannot be copied to " + (dir / "images").string() + ": " + ec.message());
    ++r.images;
    const TimestampNs t = f.t_ns + shift;
    while (k + 1 < track.size() && track[k + 1].t_ns <= t) ++k;
    if (k + 1 >= track.size() || track[k].t_ns > t) continue;
    const Fix& a = track[k];
    const Fix& b = track[k + 1];
    if (b.t_ns - a.t_ns > kMaxPriorGapNs) continue;
    const double u = static_cast<double>(t - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
    const Eigen::Vector3d p = a.p_W + u * (b.p_W - a.p_W);
    priors += fmt::format("{} {:.4f} {:.4f} {:.4f}\n", name, p.x(), p.y(), p.z());
    ++r.images_with_prior;
  }

  write_text(dir / "cameras.txt",
             fmt::format("# Camera list with one line of data per camera:\n"
                         "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n"
                         "# Number of cameras: 1\n{}\n",
                         colmap_camera_line(cam)));
  write_text(dir / "gnss_priors.txt", priors);
  write_text(dir / "origin.txt",
             fmt::format("# ENU origin of gnss_priors.txt ({}): latitude_deg longitude_deg height_m (WGS84 ellipsoid)\n"
                         "{} {} {}\n",
                         r.origin_from_session ? "session.yaml origin" : "the first 3D GNSS fix",
                         r.origin.latitude_deg, r.origin.longitude_deg, r.origin.height_m));
  write_text(dir / "run_colmap.sh", run_script(cam));
  fs::permissions(dir / "run_colmap.sh",
                  fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec,
                  fs::perm_options::add, ec);
  return r;
}

}  // namespace geoposed::export_
