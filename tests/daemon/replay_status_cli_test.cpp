// `geoposectl status` during a replay (issue 15): the status comes from the same source as
// in `run` (app::StatusReporter over the pipeline's counters), so a client that watches
// initialised poses also reads "tracking" and "initialised" from status, not an empty
// state and "filter: not initialised".

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <thread>

#include "child.hpp"
#include "run.hpp"
#include "temp_dir.hpp"

namespace geoposed {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

TEST(ReplayStatusCli, StatusDuringAReplayShowsTheFilterThatTheWatchedPosesComeFrom) {
  testing::TempDir dir;
  const auto sim = testing::run({GEOPOSED_BINARY, "simulate", "--out", (dir / "s").string(),
                                 "--scenario", "smoke", "--seed", "3", "--duration", "8",
                                 "--no-camera"});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const std::string socket = (dir / "p.sock").string();
  // Serves, starts once a client subscribed, keeps serving after the end while a client
  // is connected.
  testing::Child replay({GEOPOSED_BINARY, "replay", (dir / "s").string(), "--no-slam",
                         "--socket", socket, "--wait-clients", "1", "--linger", "60",
                         "--imu-poses"});
  for (int i = 0; i < 750 && !fs::exists(socket); ++i)  // up to 15 s (a loaded machine)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_TRUE(fs::exists(socket)) << replay.err();

  testing::Child watch({GEOPOSECTL_BINARY, "--socket", socket, "watch", "--json"});
  bool initialised_pose = false;
  while (!initialised_pose) {
    const auto line = watch.read_line(15000);
    ASSERT_TRUE(line) << "no initialised pose; replay stderr:\n" << replay.err();
    const json j = json::parse(*line);
    initialised_pose = j.value("source", "") == "filter" && j.value("initialised", false);
  }

  // The status is published periodically and at the end of the replay: wait for the
  // one that covers the poses seen (bounded; the final one must say so).
  json st;
  for (int i = 0; i < 200; ++i) {
    const auto r = testing::run({GEOPOSECTL_BINARY, "--socket", socket, "status", "--json"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    st = json::parse(r.out);
    if (st.value("filter_initialised", false)) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_TRUE(st.value("filter_initialised", false)) << st.dump();
  EXPECT_EQ(st.value("state", "").substr(0, 8), "tracking") << st.dump();
  for (const char* sensor : {"imu0", "gnss0"}) {
    ASSERT_TRUE(st["sensors"].contains(sensor)) << st.dump();
    EXPECT_GT(st["sensors"][sensor]["samples"].get<std::uint64_t>(), 0u) << st.dump();
  }

  const auto human = testing::run({GEOPOSECTL_BINARY, "--socket", socket, "status"});
  EXPECT_NE(human.out.find("initialised"), std::string::npos) << human.out;
  EXPECT_EQ(human.out.find("not initialised"), std::string::npos) << human.out;

  watch.stop(SIGTERM);
  EXPECT_EQ(replay.wait_exit(30000), 0) << replay.err();
}

}  // namespace
}  // namespace geoposed
