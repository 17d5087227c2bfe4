// `geoposed refine` as users call it: the real executable on a short simulated walk
// (10 Hz, 320x240, so that it stays under a minute on two cores): its files are
// well-formed, its reference is geo-referenced and near the simulator's truth (the
// bench library's ATE and rotation, beside replay's camera.tum), the same session gives
// the same files, and sessions it cannot refine give a clear error naming the file
// (issue 13). One test on the walk: ctest runs each test in its own process, and the
// walk (simulate, replay, refine twice) is the expensive part.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>

#include "geoposed/bench/evaluate.hpp"
#include "geoposed/bench/tum_checked.hpp"
#include "run.hpp"
#include "temp_dir.hpp"

namespace geoposed {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::read_file;
using testing::run;

/// square-walk's first 24 s (the start, a stop-free side and a corner), camera at 10 Hz
/// and 320x240 (intrinsics scaled with it).
constexpr const char* kScenario = R"(name: refine-test
description: "square-walk's start, camera 10 Hz 320x240"
duration_s: 24
origin: {latitude_deg: 47.070714, longitude_deg: 15.438129, height_m: 353.0}
scene: {layout: graz, seed: 7}
trajectory:
  route: [[-22, -20], [22, -20], [22, 20], [-22, 20]]
  speed_mps: 1.3
  corner_radius_m: 4
  height_m: 1.5
  start_still_s: 3.0
  yaw_offset_deg: -75
  tilt_up_deg: 10
  pans: [{amplitude_deg: 15, period_s: 11}, {amplitude_deg: 5, period_s: 3.7}]
  step_hz: 1.8
  bob_m: 0.025
  sway_m: 0.02
  gait_pitch_deg: 0.6
  gait_roll_deg: 0.8
  tremor_deg: 0.3
  imu_mount: tablet
cam0: {rate_hz: 10, resolution: [320, 240], intrinsics: [250, 250, 159.5, 119.5], exposure_ms: 10, blur_samples: 3}
imu0: {update_rate: 200}
gnss0: {receiver: consumer, rate_hz: 1, p_imu_antenna: [0.0, 0.08, -0.005]}
mag0: {rate_hz: 50}
)";

json read_json(const fs::path& file) { return json::parse(read_file(file)); }

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

TEST(RefineCli, RefinesASimulatedWalk) {
  testing::TempDir dir;
  testing::write_file(dir / "scenario.yaml", kScenario);
  const std::string session = (dir / "s").string();
  const fs::path replay_dir = dir / "replay", out = dir / "refine";
  const auto sim = run({GEOPOSED_BINARY, "simulate", "--out", session, "--scenario",
                        (dir / "scenario.yaml").string(), "--seed", "4", "--quiet"});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const auto rep = run({GEOPOSED_BINARY, "replay", session, "--out", replay_dir.string(), "--quiet"});
  ASSERT_EQ(rep.exit_code, 0) << rep.err;
  const auto ref_run = run({GEOPOSED_BINARY, "refine", session, "--out", out.string(), "--quiet"});
  ASSERT_EQ(ref_run.exit_code, 0) << ref_run.err;
  EXPECT_EQ(ref_run.err.find("frame "), std::string::npos) << ref_run.err;  // --quiet
  const json j = read_json(out / "refine.json");

  // reference.tum: sorted, finite, unit quaternions (read_tum_checked), one row per
  // registered frame, and most frames registered.
  const bench::TumTrajectory ref = bench::read_tum_checked(out / "reference.tum");
  EXPECT_EQ(ref.poses.size(), j.at("frames_registered").get<std::size_t>());
  EXPECT_EQ(j.at("frames_total").get<std::size_t>(), 240u);
  EXPECT_GE(j.at("frames_registered").get<double>(), 0.7 * j.at("frames_total").get<double>());
  // Its rows are frames of the session: exposure times as replay's camera.tum has them.
  const bench::TumTrajectory camera = bench::read_tum_checked(replay_dir / "camera.tum");
  std::set<TimestampNs> camera_t;
  for (const StampedPose& p : camera.poses) camera_t.insert(p.t_ns);
  for (const StampedPose& p : ref.poses) EXPECT_TRUE(camera_t.count(p.t_ns)) << p.t_ns;
  // points.ply: the header's count is the number of vertex lines.
  const auto ply = lines_of(read_file(out / "points.ply"));
  ASSERT_GT(ply.size(), 7u);
  EXPECT_EQ(ply[0], "ply");
  const std::size_t end = static_cast<std::size_t>(
      std::find(ply.begin(), ply.end(), "end_header") - ply.begin());
  ASSERT_LT(end, ply.size());
  EXPECT_EQ(ply.size() - end - 1, j.at("points").get<std::size_t>());
  EXPECT_NE(std::find(ply.begin(), ply.end(),
                      "element vertex " + std::to_string(j.at("points").get<std::size_t>())),
            ply.end());
  EXPECT_GT(j.at("points").get<int>(), 200);

  // covariance.csv: a row per registered frame (stride 1), 1 + 21 fields, positive
  // variances, positions better than the GNSS (metres) and worse than a millimetre.
  const auto cov = lines_of(read_file(out / "covariance.csv"));
  ASSERT_FALSE(cov.empty());
  EXPECT_EQ(cov[0][0], '#');
  EXPECT_EQ(cov.size() - 1, ref.poses.size()) << j.at("covariance").dump();
  for (std::size_t i = 1; i < cov.size(); ++i) {
    std::vector<double> v;
    std::istringstream row(cov[i]);
    for (std::string f; std::getline(row, f, ',');) v.push_back(std::stod(f));
    ASSERT_EQ(v.size(), 22u) << cov[i];
    EXPECT_EQ(static_cast<TimestampNs>(v[0]), ref.poses[i - 1].t_ns);
    // Diagonal of the upper triangle: indices 0, 6, 11, 15, 18, 20 after the stamp.
    for (int d : {1, 7, 12, 16, 19, 21}) EXPECT_GT(v[static_cast<std::size_t>(d)], 0) << cov[i];
    const double position_var = v[1] + v[7] + v[12];
    EXPECT_LT(position_var, 4.0);
    EXPECT_GT(position_var, 1e-6);
  }

  // refine.json: the figures the issue asks for.
  EXPECT_GT(j.at("reprojection_rms_px").get<double>(), 0.0);
  EXPECT_LT(j.at("reprojection_rms_px").get<double>(), 1.5);
  EXPECT_GT(j.at("inliers").get<int>(), 1000);
  EXPECT_GE(j.at("gnss").at("anchors").get<int>(), 20);
  EXPECT_GT(j.at("gnss").at("residual_rms_m").at("horizontal").get<double>(), 0.0);
  EXPECT_TRUE(j.at("bundle_adjustment").at("converged").get<bool>()) << j.dump(2);
  EXPECT_GT(j.at("wall_time_s").get<double>(), 0.0);
  EXPECT_TRUE(j.at("origin").contains("latitude_deg"));

  // Against the truth (bench's evaluation, no alignment: geo-referenced as written), beside
  // replay's camera.tum. Bounds that catch a broken reference (a wrong frame convention,
  // a lost scale, poses off by the GNSS error many times over), not "better than
  // camera.tum": on these short walks it is not (docs/refine.md, docs/BENCHMARKS.md).
  bench::EvaluateOptions o;
  const bench::RunReport replay = bench::evaluate_run(session, replay_dir, o);
  const bench::RunReport refine = bench::evaluate_run(session, out, o);
  const bench::TrajectoryReport* cam = replay.trajectory("camera");
  const bench::TrajectoryReport* reference = refine.trajectory("reference");
  ASSERT_NE(cam, nullptr);
  ASSERT_NE(reference, nullptr);
  ASSERT_TRUE(reference->error.empty()) << reference->error;
  EXPECT_EQ(reference->associated, ref.poses.size());
  const double ate_ref = reference->ate.position.rmse, ate_cam = cam->ate.position.rmse;
  const double rot_ref = reference->ate.rotation.rmse, rot_cam = cam->ate.rotation.rmse;
  RecordProperty("ate_reference_m", std::to_string(ate_ref));
  RecordProperty("ate_camera_m", std::to_string(ate_cam));
  RecordProperty("rotation_reference_deg", std::to_string(rot_ref));
  RecordProperty("rotation_camera_deg", std::to_string(rot_cam));
  EXPECT_LT(ate_ref, 1.5 * ate_cam) << "reference " << ate_ref << " m, camera " << ate_cam << " m";
  EXPECT_LT(rot_ref, 4.0) << "reference " << rot_ref << " deg, camera " << rot_cam << " deg";
  EXPECT_LT(reference->ate.tilt.rmse, 1.0);
  // The shape after an SE(3) alignment: metres, not tens of metres (scale kept).
  bench::EvaluateOptions se3;
  se3.alignment = bench::AlignmentMethod::kSe3;
  const bench::RunReport aligned = bench::evaluate_run(session, out, se3);
  EXPECT_LT(aligned.trajectory("reference")->ate.position.rmse, 2.5);

  // Determinism: the same session, the same files (refine.json but for the wall times).
  const fs::path again = dir / "refine-again";
  const auto r2 = run({GEOPOSED_BINARY, "refine", session, "--out", again.string(), "--quiet"});
  ASSERT_EQ(r2.exit_code, 0) << r2.err;
  for (const char* f : {"reference.tum", "points.ply", "covariance.csv"})
    EXPECT_EQ(read_file(out / f), read_file(again / f)) << f;
  json a = j, b = read_json(again / "refine.json");
  for (json* x : {&a, &b}) {
    x->erase("wall_time_s");
    x->erase("timings_s");
  }
  EXPECT_EQ(a, b);
}

TEST(RefineCli, AnEmptySessionIsAnErrorNamingIt) {
  testing::TempDir dir;
  const fs::path empty = dir / "empty";
  fs::create_directories(empty);
  const auto r = run({GEOPOSED_BINARY, "refine", empty.string(), "--out", (dir / "o1").string()});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find(empty.string()), std::string::npos) << r.err;
}

TEST(RefineCli, ASessionWithoutCameraIsAnErrorNamingIt) {
  testing::TempDir dir;
  const fs::path s = dir / "no-camera";
  const auto sim = run({GEOPOSED_BINARY, "simulate", "--out", s.string(), "--scenario", "smoke",
                        "--duration", "4", "--no-camera", "--quiet"});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const auto r = run({GEOPOSED_BINARY, "refine", s.string(), "--out", (dir / "o2").string()});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find(s.string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("cam0"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "o2" / "reference.tum"));
}

TEST(RefineCli, ASessionWithoutGnssIsAnErrorNamingIt) {
  // A short session with a camera, without its gnss0 stream.
  testing::TempDir dir;
  const fs::path s = dir / "no-gnss";
  const auto sim = run({GEOPOSED_BINARY, "simulate", "--out", s.string(), "--scenario", "smoke",
                        "--duration", "3", "--quiet"});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  fs::remove_all(s / "gnss0");
  const auto r = run({GEOPOSED_BINARY, "refine", s.string(), "--out", (dir / "o3").string()});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find(s.string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("gnss0"), std::string::npos) << r.err;
}

TEST(RefineCli, MissingOutIsAUsageError) {
  const auto r = run({GEOPOSED_BINARY, "refine", "some-session"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--out"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace geoposed
