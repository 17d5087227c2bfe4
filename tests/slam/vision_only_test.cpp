// SLAM without the filter's priors (no GNSS): the vision-only start.
//  - VisionOnlyInitialiser on noise-free synthetic bearings: a pure rotation gives a
//    rotation-only pose (the true rotation, the centre held) and no map; a frame with
//    parallax gives the two-keyframe map whose relative pose is the true one up to scale
//    (rotation exact, translation direction exact, length = the configured baseline) and
//    whose points are the true ones in that scale.
//  - rotation_ransac with 20 % outliers; ImuAttitude's gravity and gyro integration.
//  - A rendered walk (`simulate --scenario smoke`, seed 1) with its GNSS removed: the
//    vision-only map (5-point start, tracking, keyframes, BA with the fixed gauge) through
//    replay and bench --align sim3.
//  - The real EuRoC clip (no GNSS) through `geoposed replay` and `geoposed bench
//    --align sim3`: >= 95 % of frames tracked, the Sim(3) ATE and orientation error below
//    bounds measured with margin (docs/BENCHMARKS.md, "SLAM without GNSS").

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "geoposed/slam/geometry.hpp"
#include "geoposed/slam/imu_attitude.hpp"
#include "geoposed/slam/vision_only_init.hpp"
#include "run.hpp"
#include "temp_dir.hpp"

namespace geoposed::slam {
namespace {

constexpr double kDeg = 3.14159265358979 / 180.0;

Eigen::Quaterniond rot(double angle_deg, const Eigen::Vector3d& axis) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle_deg * kDeg, axis.normalized()));
}

/// Points 4-8 m in front of camera 0 (z forward), spread over its view.
std::vector<Eigen::Vector3d> scene(int n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), d(4.0, 8.0);
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < n; ++i) {
    const double z = d(rng);
    p.emplace_back(0.6 * z * u(rng), 0.45 * z * u(rng), z);
  }
  return p;
}

/// Bearings by feature id of points p_W seen from T_W_C.
std::map<std::uint64_t, Eigen::Vector3d> view(const std::vector<Eigen::Vector3d>& p_W,
                                              const Pose& T_W_C) {
  std::map<std::uint64_t, Eigen::Vector3d> b;
  for (std::size_t i = 0; i < p_W.size(); ++i)
    b.emplace(i, (T_W_C.inverse() * p_W[i]).normalized());
  return b;
}

double angle_deg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return Eigen::AngleAxisd(a.conjugate() * b).angle() / kDeg;
}

TEST(VisionOnlyInit, FirstFrameDefinesTheWorldWithTheGravityHint) {
  VisionOnlyInitialiser init;
  const auto pts = scene(150, 1);
  const Eigen::Quaterniond q_hint = rot(100, {1, 0.2, 0});
  const VisionOnlyStep s = init.process(0, view(pts, Pose{}), q_hint);
  ASSERT_TRUE(s.T_W_C);
  EXPECT_TRUE(s.rotation_only);
  EXPECT_FALSE(s.map);
  EXPECT_LT(angle_deg(s.T_W_C->q, q_hint), 1e-9);
  EXPECT_EQ(s.T_W_C->p, Eigen::Vector3d::Zero());
}

TEST(VisionOnlyInit, TooFewFeaturesGiveNothing) {
  VisionOnlyInitialiser init;
  const VisionOnlyStep s = init.process(0, view(scene(20, 2), Pose{}), std::nullopt);
  EXPECT_FALSE(s.T_W_C);
  EXPECT_FALSE(init.has_reference());
}

TEST(VisionOnlyInit, PureRotationGivesRotationOnlyPoses) {
  VisionOnlyInitialiser init;
  const auto p_C0 = scene(150, 3);
  const Eigen::Quaterniond q_W_C0 = rot(30, {0, 1, 1});  // the IMU's gravity-aligned hint
  const Pose T_W_C0{q_W_C0, Eigen::Vector3d::Zero()};
  std::vector<Eigen::Vector3d> p_W;
  for (const auto& p : p_C0) p_W.push_back(T_W_C0 * p);
  ASSERT_TRUE(init.process(0, view(p_W, T_W_C0), q_W_C0).T_W_C);
  // Turn by 6 deg about a tilted axis, no translation: no parallax, nothing to triangulate.
  const Pose T_W_C1{(q_W_C0 * rot(6, {0.3, 1, 0.1})).normalized(), Eigen::Vector3d::Zero()};
  const VisionOnlyStep s = init.process(50'000'000, view(p_W, T_W_C1), std::nullopt);
  ASSERT_TRUE(s.T_W_C);
  EXPECT_TRUE(s.rotation_only);
  EXPECT_FALSE(s.map);
  EXPECT_LT(angle_deg(s.T_W_C->q, T_W_C1.q), 1e-6);
  EXPECT_LT(s.T_W_C->p.norm(), 1e-12);
}

TEST(VisionOnlyInit, BrokenTracksDropTheReferenceAndTheNextFrameStartsAnew) {
  VisionOnlyInitialiser init;
  const auto pts = scene(150, 6);
  ASSERT_TRUE(init.process(0, view(pts, Pose{}), std::nullopt).T_W_C);
  // After a gap the tracker's ids are new: nothing shared with the reference.
  std::map<std::uint64_t, Eigen::Vector3d> renamed;
  for (const auto& [id, f] : view(pts, Pose{})) renamed.emplace(id + 1000, f);
  const VisionOnlyStep lost = init.process(1, renamed, std::nullopt);
  EXPECT_FALSE(lost.T_W_C);
  EXPECT_FALSE(init.has_reference());
  const VisionOnlyStep again = init.process(2, renamed, std::nullopt);
  ASSERT_TRUE(again.T_W_C);
  EXPECT_TRUE(again.new_reference);
}

TEST(VisionOnlyInit, ParallaxRecoversTheTrueRelativePoseUpToScale) {
  VisionOnlyInitConfig config;
  config.baseline = 1.0;
  VisionOnlyInitialiser init(config);
  const auto p_W = scene(150, 4);  // W = camera 0 (no hint)
  ASSERT_TRUE(init.process(0, view(p_W, Pose{}), std::nullopt).T_W_C);
  // 0.6 m sideways and forward with a 4 deg turn: parallax ~5 deg at 6 m.
  const Pose T_W_C1{rot(4, {0.1, 1, 0}), Eigen::Vector3d(0.5, 0.1, 0.3)};
  const VisionOnlyStep s = init.process(100'000'000, view(p_W, T_W_C1), std::nullopt);
  ASSERT_TRUE(s.map) << "no map from a frame with parallax";
  ASSERT_TRUE(s.T_W_C);
  EXPECT_FALSE(s.rotation_only);
  const VisionOnlyMap& m = *s.map;
  EXPECT_EQ(m.t0_ns, 0);
  EXPECT_EQ(m.t1_ns, 100'000'000);
  EXPECT_LT(angle_deg(m.T_W_C1.q, T_W_C1.q), 1e-6);
  EXPECT_NEAR(m.T_W_C1.p.norm(), 1.0, 1e-9);  // the arbitrary unit
  const double scale = 1.0 / T_W_C1.p.norm();
  EXPECT_LT((m.T_W_C1.p - scale * T_W_C1.p).norm(), 1e-6);
  ASSERT_GE(m.points.size(), 140u);
  for (const auto& [id, p] : m.points) EXPECT_LT((p - scale * p_W[id]).norm(), 1e-5) << id;
  EXPECT_FALSE(init.has_reference());  // handed over to the map
}

TEST(RotationRansac, RecoversTheRotationWithOutliers) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Matrix3d R_1_2 = rot(12, {0.2, 1, -0.3}).toRotationMatrix();
  Bearings f1, f2;
  std::vector<bool> outlier;
  for (int i = 0; i < 100; ++i) {
    Eigen::Vector3d f(0.6 * n(rng), 0.4 * n(rng), 1.0);
    f.normalize();
    f1.push_back(f);
    const bool bad = i % 5 == 0;  // 20 %
    Eigen::Vector3d g = R_1_2.transpose() * f;
    if (bad) g = (g + Eigen::Vector3d(0.2 * n(rng), 0.2 * n(rng), 0)).normalized();
    f2.push_back(g);
    outlier.push_back(bad && std::acos(std::min(1.0, f.dot(R_1_2 * g))) > 0.02);
  }
  const RotationResult r = rotation_ransac(f1, f2);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_LT(Eigen::AngleAxisd(R_1_2.transpose() * r.R_1_2).angle(), 1e-9);
  for (int i : r.inliers) EXPECT_FALSE(outlier[static_cast<std::size_t>(i)]) << i;
  EXPECT_GE(r.inliers.size(), 80u);
  EXPECT_FALSE(rotation_ransac(Bearings(2, Eigen::Vector3d::UnitZ()),
                               Bearings(2, Eigen::Vector3d::UnitZ()))
                   .ok);
}

TEST(ImuAttitude, GravityFromTheSpecificForceThenTheGyro) {
  ImuAttitude att;
  EXPECT_FALSE(att.attitude_at(0));
  // Body tilted: its true attitude q_G_B (some yaw); at rest f_B = R_B_G (0, 0, g).
  const Eigen::Quaterniond q_G_B = rot(25, {1, -0.5, 0.2});
  const Eigen::Vector3d f_B = q_G_B.conjugate() * Eigen::Vector3d(0, 0, 9.81);
  const Eigen::Vector3d w_B(0, 0, 0.5);  // turning about the body z axis at 0.5 rad/s
  for (int i = 0; i <= 200; ++i)
    att.add(ImuSample{static_cast<TimestampNs>(i) * 5'000'000, i < 100 ? Eigen::Vector3d::Zero().eval() : w_B, f_B});
  // Before the turn (t = 0.25 s): the specific force points along G's z.
  const auto q0 = att.attitude_at(250'000'000);
  ASSERT_TRUE(q0);
  EXPECT_LT(((*q0 * f_B).normalized() - Eigen::Vector3d::UnitZ()).norm(), 1e-9);
  // From 0.25 s to 1 s: 100 intervals at 0.5 rad/s and the one into the turn at half
  // the rate (midpoint rule): 0.25 + 0.00125 rad about body z.
  const auto q1 = att.attitude_at(1'000'000'000);
  ASSERT_TRUE(q1);
  const Eigen::AngleAxisd d(q0->conjugate() * *q1);
  EXPECT_NEAR(d.angle(), 0.5 * 0.5 + 0.5 * 0.5 * 0.005, 1e-9);
  EXPECT_LT((d.axis() - Eigen::Vector3d::UnitZ()).norm(), 1e-9);
}

// --- The real EuRoC clip through replay and bench --------------------------------------

std::filesystem::path euroc_dir() {
  return std::filesystem::path(GEOPOSED_SHARED_DATA_DIR) / "euroc-v1_01-micro";
}

nlohmann::json read_json(const std::filesystem::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

TEST(VisionOnlyEuroc, TracksTheClipAndMeetsItsBounds) {
  const auto dir = euroc_dir();
  ASSERT_TRUE(std::filesystem::exists(dir / "mav0" / "cam0" / "data.csv"))
      << "the shared EuRoC clip is missing: " << dir;
  testing::TempDir tmp;
  const auto out = tmp.path() / "out";
  const auto r = testing::run(
      {GEOPOSED_BINARY, "replay", dir.string(), "--out", out.string(), "--sequential"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json summary = read_json(out / "summary.json");
  const auto& slam = summary.at("slam");
  const double frames = slam.at("frames").get<double>();
  const double tracked = slam.at("frames_tracked").get<double>();
  EXPECT_EQ(frames, 95);
  EXPECT_GE(tracked / frames, 0.95);
  EXPECT_EQ(slam.at("tracking_losses").get<int>(), 0);
  EXPECT_EQ(slam.at("vision_only").at("frames").get<double>(), tracked);
  EXPECT_EQ(slam.at("camera_rows_slam").get<double>(), tracked);
  EXPECT_GE(slam.at("keyframes").get<int>(), 1);  // the reference frame(s)

  const auto report = tmp.path() / "bench.json";
  // The truth is at the frame times, 50 ms apart give or take a few us.
  const auto b = testing::run({GEOPOSED_BINARY, "bench", dir.string(), out.string(), "--align",
                               "sim3", "--max-gap-ms", "60", "--json", report.string()});
  ASSERT_EQ(b.exit_code, 0) << b.err;
  const nlohmann::json j = read_json(report);
  const auto& cam = j.at("trajectories").at("camera");
  EXPECT_EQ(cam.at("associated").get<double>(), tracked);
  // Measured (docs/BENCHMARKS.md): 0.001 m and 0.09 deg; the MAV stands still, so the
  // positions do not fix the rotation and it is fitted to the orientations.
  EXPECT_TRUE(cam.at("alignment").at("rotation_from_orientations").get<bool>());
  EXPECT_LT(cam.at("ate").at("position_m").at("rmse").get<double>(), 0.01);
  EXPECT_LT(cam.at("rotation_deg").at("angle").at("rmse").get<double>(), 0.3);

  // Gravity from the IMU: with only the yaw fitted, the tilt is SLAM's own (0.68 deg).
  const auto report4 = tmp.path() / "bench4.json";
  const auto b4 = testing::run({GEOPOSED_BINARY, "bench", dir.string(), out.string(), "--align",
                                "posyaw", "--max-gap-ms", "60", "--json", report4.string()});
  ASSERT_EQ(b4.exit_code, 0) << b4.err;
  const nlohmann::json j4 = read_json(report4);
  const auto& cam4 = j4.at("trajectories").at("camera");
  EXPECT_LT(cam4.at("rotation_deg").at("tilt").at("rmse").get<double>(), 1.5);
}

TEST(VisionOnlyRendered, AWalkWithoutGnssGetsAMapAtArbitraryScale) {
  testing::TempDir tmp;
  const auto session = tmp.path() / "s";
  const auto sim = testing::run({GEOPOSED_BINARY, "simulate", "--out", session.string(),
                                 "--scenario", "smoke", "--seed", "1", "--duration", "15"});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  std::filesystem::remove_all(session / "gnss0");  // no GNSS: the filter never initialises
  std::filesystem::remove_all(session / "pps0");
  const auto out = tmp.path() / "out";
  const auto r = testing::run(
      {GEOPOSED_BINARY, "replay", session.string(), "--out", out.string(), "--sequential"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json summary = read_json(out / "summary.json");
  EXPECT_FALSE(summary.at("filter_initialised").get<bool>());
  const auto& slam = summary.at("slam");
  SCOPED_TRACE(slam.dump());
  const double frames = slam.at("frames").get<double>();
  EXPECT_EQ(frames, 150);
  EXPECT_GE(slam.at("frames_tracked").get<double>() / frames, 0.9);
  EXPECT_GE(slam.at("vision_only").at("maps").get<int>(), 1);
  EXPECT_GE(slam.at("keyframes").get<int>(), 5);
  // Rotation-only until the walk gives parallax, then the map.
  EXPECT_LT(slam.at("vision_only").at("frames_rotation_only").get<double>(), 0.5 * frames);

  const auto report = tmp.path() / "bench.json";
  const auto b = testing::run({GEOPOSED_BINARY, "bench", session.string(), out.string(),
                               "--align", "sim3", "--json", report.string()});
  ASSERT_EQ(b.exit_code, 0) << b.err;
  const nlohmann::json j = read_json(report);
  const auto& kf = j.at("trajectories").at("keyframes");
  const auto& cam = j.at("trajectories").at("camera");
  // Measured on seed 1 (docs/BENCHMARKS.md, "SLAM without GNSS"): camera 0.088 m, keyframes
  // 0.028 m and 0.32 deg; the bounds leave about 3x margin.
  EXPECT_FALSE(cam.at("alignment").at("degenerate").get<bool>());
  EXPECT_LT(cam.at("ate").at("position_m").at("rmse").get<double>(), 0.25);
  EXPECT_LT(kf.at("ate").at("position_m").at("rmse").get<double>(), 0.12);
  EXPECT_LT(kf.at("rotation_deg").at("angle").at("rmse").get<double>(), 1.0);
}

}  // namespace
}  // namespace geoposed::slam
