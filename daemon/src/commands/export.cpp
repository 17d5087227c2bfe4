// `geoposed export colmap SESSION DIR` (../shared/spec/cli.md): the session's images,
// cameras.txt in the COLMAP model of its calibration and the GNSS positions as priors for
// COLMAP's model_aligner, with a script that runs COLMAP (geoposed::export does the work).

#include <fmt/format.h>

#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/conventions.hpp"
#include "commands.hpp"
#include "geoposed/core/error.hpp"
#include "geoposed/export/colmap_export.hpp"

namespace geoposed::commands {
namespace {

struct ExportOptions {
  std::string session, dir;
};

int run_export_colmap(const ExportOptions& o) {
  export_::ColmapExportResult r;
  try {
    r = export_::export_colmap(o.session, o.dir);
  } catch (const InputError& e) {
    std::cerr << fmt::format("geoposed export colmap: {}\n", e.what());
    return cli::kFailure;
  }
  if (r.images_with_prior == 0)
    std::cerr << "geoposed export colmap: no frame lies between two 3D GNSS fixes: "
                 "gnss_priors.txt is empty (model_aligner will have nothing to align to)\n";
  nlohmann::ordered_json j;
  j["dir"] = o.dir;
  j["camera_model"] = r.camera_model;
  j["images"] = r.images;
  j["images_with_prior"] = r.images_with_prior;
  j["gnss_fixes"] = r.gnss_fixes;
  j["origin"] = {{"latitude_deg", r.origin.latitude_deg},
                 {"longitude_deg", r.origin.longitude_deg},
                 {"height_m", r.origin.height_m},
                 {"source", r.origin_from_session ? "session" : "first_fix"}};
  j["files"] = {"images/", "cameras.txt", "gnss_priors.txt", "origin.txt", "run_colmap.sh"};
  std::cout << j.dump(2) << "\n";
  return cli::kOk;
}

}  // namespace

void register_export(CLI::App& app, int& exit_code) {
  CLI::App* exp = app.add_subcommand("export", "A session written out for other tools");
  exp->require_subcommand(1);
  auto o = std::make_shared<ExportOptions>();
  CLI::App* cmd = exp->add_subcommand(
      "colmap",
      "The session's images, cameras.txt (OPENCV / OPENCV_FISHEYE / PINHOLE from cam0's "
      "calibration), GNSS positions as model_aligner priors, and run_colmap.sh");
  cmd->add_option("SESSION", o->session, "The session folder (session-format.md)")->required();
  cmd->add_option("DIR", o->dir, "Where to write (created)")->required();
  cmd->footer(
      "gnss_priors.txt has one line NAME EAST NORTH UP [m] per frame between two 3D fixes at "
      "most 2 s apart (the antenna position, interpolated at the frame time; the lever arm "
      "to the camera is not applied), in ENU at origin.txt (session.yaml's origin, else the "
      "first 3D fix): model_aligner --ref_is_gps 0 --alignment_type custom.\n");
  cmd->callback([o, &exit_code] { exit_code = run_export_colmap(*o); });
}

}  // namespace geoposed::commands
