// Issue 12, the service side: a replay with SLAM served on a real Unix socket, watched by
// `geoposectl watch --json --camera --keyframes` (a real client of the socket). The client
// gets the camera-pose stream with the filter's poses and SLAM's (source "slam", frame
// camera), and KeyframePose messages whose revisions rise per keyframe as bundle
// adjustment refines them, the last revision of each being the final keyframes.tum pose;
// `geoposectl status` during the replay shows SLAM's state.

#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "child.hpp"
#include "geoposed/core/tum.hpp"
#include "run.hpp"
#include "temp_dir.hpp"

namespace geoposed {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

TEST(ReplaySlamService, ClientsGetSlamCameraPosesAndKeyframesWithRisingRevisions) {
  testing::TempDir dir;
  const auto sim = testing::run({GEOPOSED_BINARY, "simulate", "--out", (dir / "s").string(),
                                 "--scenario", "smoke", "--seed", "3", "--duration", "12"});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const std::string socket = (dir / "p.sock").string();
  // Real time, so that status requests meet a running SLAM; starts once the watcher
  // subscribed, so that it gets the whole stream.
  testing::Child replay({GEOPOSED_BINARY, "replay", (dir / "s").string(), "--out",
                         (dir / "o").string(), "--socket", socket, "--speed", "1", "--wait-clients",
                         "1"});
  for (int i = 0; i < 750 && !fs::exists(socket); ++i)  // up to 15 s (a loaded machine)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_TRUE(fs::exists(socket)) << replay.err();

  testing::Child watch(
      {GEOPOSECTL_BINARY, "--socket", socket, "watch", "--json", "--camera", "--keyframes"});
  std::vector<json> lines;
  // SLAM's state in the status, while the replay runs: asked until it has keyframes
  // (bounded), reading the watcher's lines meanwhile.
  json slam_status;
  const auto has_keyframes = [&] {
    return slam_status.is_object() && slam_status.value("keyframes", 0) > 0;
  };
  for (int i = 0; i < 300 && !has_keyframes(); ++i) {
    while (auto line = watch.read_line(20)) lines.push_back(json::parse(*line));
    const auto r = testing::run({GEOPOSECTL_BINARY, "--socket", socket, "status", "--json"});
    if (r.exit_code != 0) break;  // the replay ended first
    const json st = json::parse(r.out);
    if (st.contains("slam")) slam_status = st["slam"];
  }
  ASSERT_TRUE(slam_status.is_object()) << "no SLAM in the status; replay:\n" << replay.err();
  EXPECT_GT(slam_status["keyframes"].get<int>(), 0) << slam_status.dump();
  EXPECT_GT(slam_status["map_points"].get<int>(), 0) << slam_status.dump();
  EXPECT_GT(slam_status["frames"].get<int>(), 0) << slam_status.dump();
  EXPECT_EQ(slam_status["frames_dropped"], 0);
  const std::string state = slam_status["state"];
  EXPECT_TRUE(state == "tracking" || state == "lost" || state == "initialising") << state;

  // The replay ends, the publisher closes the connection: the watcher reaches EOF.
  for (;;) {
    auto line = watch.read_line(30000);
    if (!line) break;
    lines.push_back(json::parse(*line));
  }
  EXPECT_EQ(watch.wait_exit(10000), 0) << watch.err();
  EXPECT_EQ(replay.wait_exit(30000), 0) << replay.err();
  EXPECT_EQ(watch.err().find("dropped"), std::string::npos) << watch.err();

  int filter_camera = 0, slam_camera = 0;
  std::map<std::uint64_t, std::vector<json>> revisions;  // per keyframe id, in arrival order
  for (const json& j : lines) {
    if (j.contains("keyframe_id")) {
      EXPECT_EQ(j["source"], "keyframe");
      EXPECT_EQ(j["frame"], "camera");
      revisions[j["keyframe_id"].get<std::uint64_t>()].push_back(j);
      continue;
    }
    EXPECT_EQ(j["frame"], "camera") << j.dump();
    if (j["source"] == "slam") ++slam_camera;
    if (j["source"] == "filter") ++filter_camera;
  }
  EXPECT_GT(filter_camera, 50);
  EXPECT_GT(slam_camera, 20) << "filter camera poses: " << filter_camera;

  const json summary = json::parse(testing::read_file(dir / "o" / "summary.json"));
  const auto keyframes = read_tum(dir / "o" / "keyframes.tum");
  ASSERT_EQ(revisions.size(), keyframes.size());
  EXPECT_EQ(revisions.size(), summary["slam"]["keyframes"].get<std::size_t>());
  std::size_t refined = 0;
  for (const auto& [id, revs] : revisions) {
    for (std::size_t k = 1; k < revs.size(); ++k)
      EXPECT_GT(revs[k]["revision"].get<int>(), revs[k - 1]["revision"].get<int>())
          << "keyframe " << id;
    if (revs.size() > 1) ++refined;
    // The last revision a client holds is the final, bundle-adjusted pose of keyframes.tum.
    const json& last = revs.back();
    const auto row = std::find_if(keyframes.begin(), keyframes.end(), [&](const StampedPose& p) {
      return p.t_ns == last["t_ns"].get<std::int64_t>();
    });
    ASSERT_NE(row, keyframes.end()) << "keyframe " << id << " at " << last["t_ns"];
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(last["p_W"][i].get<double>(), row->pose.p(i), 2e-9);
    const Eigen::Quaterniond q(last["q_W"][0].get<double>(), last["q_W"][1].get<double>(),
                               last["q_W"][2].get<double>(), last["q_W"][3].get<double>());
    EXPECT_GT(std::fabs(q.dot(row->pose.q)), 1.0 - 1e-9) << "keyframe " << id;
  }
  EXPECT_GT(refined, 0u) << "no keyframe was sent again with a higher revision";
}

}  // namespace
}  // namespace geoposed
