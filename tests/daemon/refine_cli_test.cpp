// `geoposed refine` as users call it: the real executable on a short simulated walk
// (10 Hz, 320x240, so that it stays well under a minute on two cores): its reference is
// closer to the simulator's truth than replay's camera.tum (the bench library's ATE and
// rotation), its files are well-formed and deterministic, and sessions it cannot refine
// give a clear error naming the file (issue 13).

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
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

class RefineCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir;
    testing::write_file(*dir_ / "scenario.yaml", kScenario);
    const auto s = run({GEOPOSED_BINARY, "simulate", "--out", session(), "--scenario",
                        (*dir_ / "scenario.yaml").string(), "--seed", "4", "--quiet"});
    ASSERT_EQ(s.exit_code, 0) << s.err;
    const auto r = run({GEOPOSED_BINARY, "replay", session(), "--out", replay_dir(), "--quiet"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    refine_ = new testing::RunResult(
        run({GEOPOSED_BINARY, "refine", session(), "--out", refine_dir(), "--quiet"}));
  }
  static void TearDownTestSuite() {
    delete refine_;
    delete dir_;
  }
  static std::string session() { return (*dir_ / "s").string(); }
  static std::string replay_dir() { return (*dir_ / "replay").string(); }
  static std::string refine_dir() { return (*dir_ / "refine").string(); }
  static json refine_json() { return json::parse(read_file(fs::path(refine_dir()) / "refine.json")); }

  static testing::TempDir* dir_;
  static testing::RunResult* refine_;
};
testing::TempDir* RefineCli::dir_ = nullptr;
testing::RunResult* RefineCli::refine_ = nullptr;

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

TEST_F(RefineCli, WritesWellFormedFiles) {
  ASSERT_EQ(refine_->exit_code, 0) << refine_->err;
  EXPECT_EQ(refine_->err.find("frame "), std::string::npos) << refine_->err;  // --quiet
  const json j = refine_json();
  const fs::path out = refine_dir();
  // reference.tum: sorted, finite, unit quaternions (read_tum_checked), one row per
  // registered frame, and most frames registered.
  const bench::TumTrajectory ref = bench::read_tum_checked(out / "reference.tum");
  EXPECT_EQ(ref.poses.size(), j.at("frames_registered").get<std::size_t>());
  EXPECT_EQ(j.at("frames_total").get<std::size_t>(), 240u);
  EXPECT_GE(j.at("frames_registered").get<double>(), 0.8 * j.at("frames_total").get<double>());
  // Its rows are frames of the session: exposure times as replay's camera.tum has them.
  const bench::TumTrajectory camera = bench::read_tum_checked(fs::path(replay_dir()) / "camera.tum");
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
}

TEST_F(RefineCli, ReferenceIsCloserToTheTruthThanReplaysCamera) {
  ASSERT_EQ(refine_->exit_code, 0) << refine_->err;
  bench::EvaluateOptions o;  // no alignment: geo-referenced, as the files are
  const bench::RunReport replay = bench::evaluate_run(session(), replay_dir(), o);
  const bench::RunReport refine = bench::evaluate_run(session(), refine_dir(), o);
  const bench::TrajectoryReport* camera = replay.trajectory("camera");
  const bench::TrajectoryReport* reference = refine.trajectory("reference");
  ASSERT_NE(camera, nullptr);
  ASSERT_NE(reference, nullptr);
  ASSERT_TRUE(reference->error.empty()) << reference->error;
  EXPECT_GE(reference->associated, 190u);
  const double ate_ref = reference->ate.position.rmse, ate_cam = camera->ate.position.rmse;
  const double rot_ref = reference->ate.rotation.rmse, rot_cam = camera->ate.rotation.rmse;
  RecordProperty("ate_reference_m", std::to_string(ate_ref));
  RecordProperty("ate_camera_m", std::to_string(ate_cam));
  RecordProperty("rotation_reference_deg", std::to_string(rot_ref));
  RecordProperty("rotation_camera_deg", std::to_string(rot_cam));
  EXPECT_LT(ate_ref, ate_cam) << "reference " << ate_ref << " m, camera " << ate_cam << " m";
  EXPECT_LT(rot_ref, rot_cam) << "reference " << rot_ref << " deg, camera " << rot_cam << " deg";
}

TEST_F(RefineCli, SameSessionSameFiles) {
  ASSERT_EQ(refine_->exit_code, 0) << refine_->err;
  const fs::path again = *dir_ / "refine-again";
  const auto r = run({GEOPOSED_BINARY, "refine", session(), "--out", again.string(), "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"reference.tum", "points.ply", "covariance.csv"})
    EXPECT_EQ(read_file(fs::path(refine_dir()) / f), read_file(again / f)) << f;
  // refine.json: identical but for the wall times.
  json a = refine_json(), b = json::parse(read_file(again / "refine.json"));
  for (json* j : {&a, &b}) {
    j->erase("wall_time_s");
    j->erase("timings_s");
  }
  EXPECT_EQ(a, b);
}

TEST_F(RefineCli, AnEmptySessionIsAnErrorNamingIt) {
  const fs::path empty = *dir_ / "empty";
  fs::create_directories(empty);
  const auto r = run({GEOPOSED_BINARY, "refine", empty.string(), "--out", (*dir_ / "o1").string()});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find(empty.string()), std::string::npos) << r.err;
}

TEST_F(RefineCli, ASessionWithoutCameraIsAnErrorNamingIt) {
  const fs::path s = *dir_ / "no-camera";
  const auto sim = run({GEOPOSED_BINARY, "simulate", "--out", s.string(), "--scenario", "smoke",
                        "--duration", "4", "--no-camera", "--quiet"});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const auto r = run({GEOPOSED_BINARY, "refine", s.string(), "--out", (*dir_ / "o2").string()});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find(s.string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("cam0"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(*dir_ / "o2" / "reference.tum"));
}

TEST_F(RefineCli, ASessionWithoutGnssIsAnErrorNamingIt) {
  // The test session without its gnss0 stream (and its calibration block).
  const fs::path s = *dir_ / "no-gnss";
  fs::copy(session(), s, fs::copy_options::recursive);
  fs::remove_all(s / "gnss0");
  const auto r = run({GEOPOSED_BINARY, "refine", s.string(), "--out", (*dir_ / "o3").string()});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find(s.string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("gnss0"), std::string::npos) << r.err;
}

TEST_F(RefineCli, MissingOutIsAUsageError) {
  const auto r = run({GEOPOSED_BINARY, "refine", session()});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--out"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace geoposed
