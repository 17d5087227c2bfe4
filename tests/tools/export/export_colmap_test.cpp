// `geoposed export colmap SESSION DIR` (../shared/spec/cli.md) on a short simulated session:
// every frame's image copied, cameras.txt in the COLMAP model of the session's calibration
// with its exact numbers, GNSS priors at the frame times near the ground truth, a run
// script that bash accepts; a session without images and a missing one are errors.

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "geoposed/core/session.hpp"
#include "geoposed/core/time.hpp"
#include "geoposed/export/colmap_export.hpp"
#include "run.hpp"
#include "temp_dir.hpp"

namespace geoposed {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::read_file;
using testing::run;
using testing::TempDir;

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);)
    if (!l.empty() && l[0] != '#') out.push_back(l);
  return out;
}

TEST(ColmapExport, CameraLinesForEachModel) {
  CameraCalibration c;
  c.fu = 500.5, c.fv = 501, c.pu = 320, c.pv = 240.25, c.width = 640, c.height = 480;
  EXPECT_EQ(export_::colmap_camera_line(c), "1 PINHOLE 640 480 500.5 501 320 240.25");
  c.distortion_model = DistortionModel::kRadTan;
  c.distortion_coeffs = {-0.28, 0.07, 0.0002, -1e-05};
  EXPECT_EQ(export_::colmap_camera_line(c, 3), "3 OPENCV 640 480 500.5 501 320 240.25 -0.28 0.07 0.0002 -1e-05");
  c.distortion_model = DistortionModel::kEquidistant;
  EXPECT_EQ(export_::colmap_camera_model(c), "OPENCV_FISHEYE");
}

TEST(ColmapExport, ASimulatedSessionBecomesColmapInputs) {
  TempDir dir;
  const fs::path session = dir / "session", out = dir / "colmap";
  const auto sim = run({GEOPOSED_BINARY, "simulate", "--out", session.string(), "--scenario", "smoke",
                        "--seed", "3", "--duration", "5"});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const auto r = run({GEOPOSED_BINARY, "export", "colmap", session.string(), out.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);

  // Every frame of cam0/data.csv, its image byte-identical under images/.
  const auto rows = lines(read_file(session / "cam0" / "data.csv"));
  ASSERT_GT(rows.size(), 30u);
  EXPECT_EQ(j["images"].get<std::size_t>(), rows.size());
  for (const std::string& row : rows) {
    const std::string name = row.substr(row.find(',') + 1);
    ASSERT_TRUE(fs::exists(out / "images" / name)) << name;
    EXPECT_EQ(read_file(out / "images" / name), read_file(session / "cam0" / "data" / name)) << name;
  }

  // cameras.txt: the session's calibration, exactly.
  const CameraCalibration cam = *open_session(session).metadata.calibration.cam0;
  const auto cameras = lines(read_file(out / "cameras.txt"));
  ASSERT_EQ(cameras.size(), 1u);
  std::istringstream c(cameras[0]);
  int id = 0, w = 0, h = 0;
  std::string model;
  c >> id >> model >> w >> h;
  EXPECT_EQ(id, 1);
  EXPECT_EQ(model, cam.distortion_model == DistortionModel::kRadTan        ? "OPENCV"
                   : cam.distortion_model == DistortionModel::kEquidistant ? "OPENCV_FISHEYE"
                                                                           : "PINHOLE");
  EXPECT_EQ(j["camera_model"], model);
  EXPECT_EQ(w, cam.width);
  EXPECT_EQ(h, cam.height);
  std::vector<double> params;
  for (double v; c >> v;) params.push_back(v);
  std::vector<double> expected{cam.fu, cam.fv, cam.pu, cam.pv};
  expected.insert(expected.end(), cam.distortion_coeffs.begin(), cam.distortion_coeffs.end());
  EXPECT_EQ(params, expected);

  // Priors: most frames have one (the first frames come before the second fix), each the
  // antenna near the ground-truth body position (the simulator's GNSS noise and lever arm).
  std::map<std::string, TimestampNs> time_of;
  for (const std::string& row : rows)
    time_of[row.substr(row.find(',') + 1)] = std::stoll(row.substr(0, row.find(',')));
  std::vector<std::pair<TimestampNs, Eigen::Vector3d>> truth;
  for (const std::string& row : lines(read_file(session / "state_groundtruth_estimate0" / "data.csv"))) {
    std::istringstream in(row);
    std::string f;
    std::vector<double> v;
    while (std::getline(in, f, ',')) v.push_back(std::stod(f));
    truth.emplace_back(static_cast<TimestampNs>(v[0]), Eigen::Vector3d(v[1], v[2], v[3]));
  }
  ASSERT_FALSE(truth.empty());
  const auto priors = lines(read_file(out / "gnss_priors.txt"));
  EXPECT_EQ(j["images_with_prior"].get<std::size_t>(), priors.size());
  EXPECT_GE(priors.size(), rows.size() * 8 / 10);
  std::vector<double> errors;
  for (const std::string& p : priors) {
    std::istringstream in(p);
    std::string name;
    Eigen::Vector3d e;
    in >> name >> e.x() >> e.y() >> e.z();
    ASSERT_TRUE(time_of.count(name)) << p;
    const TimestampNs t = time_of[name];
    const auto it = std::min_element(truth.begin(), truth.end(), [&](const auto& a, const auto& b) {
      return std::llabs(a.first - t) < std::llabs(b.first - t);
    });
    errors.push_back((it->second - e).norm());
  }
  std::sort(errors.begin(), errors.end());
  const double median = errors[errors.size() / 2], worst = errors.back();
  std::cout << fmt::format("prior vs truth: median {:.2f} m, max {:.2f} m over {} priors\n", median,
                           worst, errors.size());
  // The smoke scenario's consumer GNSS is off by ~4 m (replay's gnss.tum: median 4.25 m,
  // max 8.1 m for this seed), so against the truth only a sanity bound...
  EXPECT_LT(median, 10.0);
  EXPECT_LT(worst, 20.0);
  // ...and exactly the fixes that replay makes, interpolated at the frame times.
  const fs::path replay = dir / "replay";
  ASSERT_EQ(run({GEOPOSED_BINARY, "replay", session.string(), "--out", replay.string(), "--no-slam"}).exit_code, 0);
  std::vector<std::pair<double, Eigen::Vector3d>> fixes;  // gnss.tum: t [s] x y z ...
  for (const std::string& row : lines(read_file(replay / "gnss.tum"))) {
    std::istringstream in(row);
    double t = 0;
    Eigen::Vector3d p;
    in >> t >> p.x() >> p.y() >> p.z();
    fixes.emplace_back(t, p);
  }
  ASSERT_GE(fixes.size(), 10u);
  for (const std::string& p : priors) {
    std::istringstream in(p);
    std::string name;
    Eigen::Vector3d e;
    in >> name >> e.x() >> e.y() >> e.z();
    const double t = static_cast<double>(time_of[name]) * 1e-9 + cam.timeshift_cam_imu_s;
    const auto b = std::upper_bound(fixes.begin(), fixes.end(), t,
                                    [](double v, const auto& f) { return v < f.first; });
    ASSERT_TRUE(b != fixes.begin() && b != fixes.end()) << p;
    const auto a = b - 1;
    const double u = (t - a->first) / (b->first - a->first);
    EXPECT_LT((a->second + u * (b->second - a->second) - e).norm(), 1e-3) << p;
  }
  EXPECT_EQ(j["origin"]["source"], "session");

  // The run script: executable, valid bash, COLMAP's steps with this camera.
  const fs::path script = out / "run_colmap.sh";
  EXPECT_NE(fs::status(script).permissions() & fs::perms::owner_exec, fs::perms::none);
  const auto syntax = run({"/bin/bash", "-n", script.string()});
  EXPECT_EQ(syntax.exit_code, 0) << syntax.err;
  const std::string text = read_file(script);
  for (const char* step : {"feature_extractor", "mapper", "model_aligner", "gnss_priors.txt"})
    EXPECT_NE(text.find(step), std::string::npos) << step;
  EXPECT_NE(text.find("--ImageReader.camera_model " + model), std::string::npos);
  // Headless: without these COLMAP 3.8 aborts for want of an OpenGL display (seen running
  // the script on this machine's Debian colmap).
  EXPECT_NE(text.find("feature_extractor --database_path database.db --image_path images \\\n"
                      "  --SiftExtraction.use_gpu 0"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("sequential_matcher --database_path database.db --SiftMatching.use_gpu 0"),
            std::string::npos)
      << text;

  // Deterministic: a second export writes the same files.
  const fs::path again = dir / "again";
  ASSERT_EQ(run({GEOPOSED_BINARY, "export", "colmap", session.string(), again.string()}).exit_code, 0);
  for (const char* f : {"cameras.txt", "gnss_priors.txt", "origin.txt", "run_colmap.sh"})
    EXPECT_EQ(read_file(out / f), read_file(again / f)) << f;
}

TEST(ColmapExport, ASessionWithoutImagesOrNoSessionIsAnError) {
  TempDir dir;
  const fs::path session = dir / "session";
  ASSERT_EQ(run({GEOPOSED_BINARY, "simulate", "--out", session.string(), "--scenario", "smoke",
                 "--seed", "3", "--duration", "2", "--no-camera"})
                .exit_code,
            0);
  const auto r = run({GEOPOSED_BINARY, "export", "colmap", session.string(), (dir / "out").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no cam0 stream"), std::string::npos) << r.err;
  const auto missing = run({GEOPOSED_BINARY, "export", "colmap", (dir / "nope").string(), (dir / "o").string()});
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("nope"), std::string::npos) << missing.err;
  const auto usage = run({GEOPOSED_BINARY, "export", "colmap", session.string()});
  EXPECT_EQ(usage.exit_code, 2);
  EXPECT_NE(usage.err.find("DIR"), std::string::npos) << usage.err;
}

}  // namespace
}  // namespace geoposed
