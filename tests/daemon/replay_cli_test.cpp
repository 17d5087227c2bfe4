// `geoposed replay` as users and the bench call it: the real executable on a simulated
// session; files written, determinism across runs, threads and speed.

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>
#include <nlohmann/json.hpp>
#include <sstream>

#include "geoposed/core/tum.hpp"
#include "run.hpp"
#include "temp_dir.hpp"

namespace geoposed {
namespace {

using nlohmann::json;
using testing::read_file;
using testing::run;

class ReplayCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir;
    const auto r = run({GEOPOSED_BINARY, "simulate", "--out", (*dir_ / "s").string(), "--scenario",
                        "smoke", "--seed", "3", "--duration", "12"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string session() { return (*dir_ / "s").string(); }
  /// `geoposed replay SESSION --out DIR --no-slam EXTRA...`; its exit status.
  static int replay_into(const testing::TempDir& out, std::vector<std::string> extra = {}) {
    std::vector<std::string> argv = {GEOPOSED_BINARY, "replay",  session(),
                                     "--out",         out.path().string(), "--no-slam"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return run(argv).exit_code;
  }
  static testing::TempDir* dir_;
};
testing::TempDir* ReplayCli::dir_ = nullptr;

TEST_F(ReplayCli, WritesTheContractFilesWithSummary) {
  testing::TempDir out;
  const auto r =
      run({GEOPOSED_BINARY, "replay", session(), "--out", out.path().string(), "--no-slam"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"filter.tum", "camera.tum", "keyframes.tum", "gnss.tum", "summary.json",
                        "filter_cov.csv", "filter_state.csv"})
    EXPECT_TRUE(std::filesystem::exists(out / f)) << f;
  const json s = json::parse(read_file(out / "summary.json"));
  for (const char* k : {"origin", "session_duration_s", "wall_time_s", "frames_processed",
                        "keyframes", "imu_samples", "gnss_fixes", "stage_timings"})
    EXPECT_TRUE(s.contains(k)) << k;
  EXPECT_EQ(s["origin_source"], "session");
  EXPECT_TRUE(s["filter_initialised"].get<bool>());
  EXPECT_GT(s["imu_samples"].get<int>(), 2000);
  EXPECT_GT(s["gnss_fixes"].get<int>(), 0);
  // filter.tum: time-ordered; one covariance row per pose row.
  const auto filter = read_tum(out / "filter.tum");
  ASSERT_GT(filter.size(), 50u);
  for (std::size_t i = 1; i < filter.size(); ++i) EXPECT_LE(filter[i - 1].t_ns, filter[i].t_ns);
  const std::string cov = read_file(out / "filter_cov.csv");
  EXPECT_EQ(static_cast<std::size_t>(std::count(cov.begin(), cov.end(), '\n')), filter.size() + 1);
  EXPECT_EQ(read_tum(out / "camera.tum").size(), s["frames_processed"].get<std::size_t>());
  EXPECT_EQ(read_tum(out / "gnss.tum").size(), s["gnss_fixes"].get<std::size_t>());
}

TEST_F(ReplayCli, SameInputsSameFilesWhateverThreadsOrSpeed) {
  testing::TempDir a, b, c;
  ASSERT_EQ(run({GEOPOSED_BINARY, "replay", session(), "--out", a.path().string(), "--no-slam"})
                .exit_code,
            0);
  ASSERT_EQ(run({GEOPOSED_BINARY, "replay", session(), "--out", b.path().string(), "--no-slam",
                 "--sequential"})
                .exit_code,
            0);
  ASSERT_EQ(run({GEOPOSED_BINARY, "replay", session(), "--out", c.path().string(), "--no-slam",
                 "--speed", "50", "--sequential"})
                .exit_code,
            0);
  for (const char* f :
       {"filter.tum", "camera.tum", "gnss.tum", "filter_cov.csv", "filter_state.csv"}) {
    const std::string ref = read_file(a / f);
    EXPECT_TRUE(ref == read_file(b / f)) << f << " differs between threaded and sequential";
    EXPECT_TRUE(ref == read_file(c / f)) << f << " differs with --speed 50";
  }
}

TEST_F(ReplayCli, ImuPosesAddAPoseAtEveryImuSampleDeterministically) {
  testing::TempDir plain, a, b;
  ASSERT_EQ(replay_into(plain), 0);
  ASSERT_EQ(replay_into(a, {"--imu-poses"}), 0);
  ASSERT_EQ(replay_into(b, {"--imu-poses", "--sequential", "--speed", "50"}), 0);
  for (const char* f : {"filter.tum", "filter_cov.csv", "filter_state.csv"})
    EXPECT_TRUE(read_file(a / f) == read_file(b / f)) << f << " differs (threads, speed)";
  // Every row of the plain replay is still there (same values), and from the first pose
  // on there is one at every IMU sample time.
  const auto with = read_tum(a / "filter.tum");
  const auto without = read_tum(plain / "filter.tum");
  ASSERT_FALSE(without.empty());
  ASSERT_GT(with.size(), without.size());
  std::multimap<TimestampNs, std::string> rows;
  for (const auto& r : with) rows.emplace(r.t_ns, format_tum_line(r));
  for (const auto& r : without) {
    const auto [lo, hi] = rows.equal_range(r.t_ns);
    bool found = false;
    for (auto it = lo; it != hi; ++it) found |= it->second == format_tum_line(r);
    EXPECT_TRUE(found) << "row at " << r.t_ns << " changed with --imu-poses";
  }
  std::istringstream imu(read_file(std::filesystem::path(session()) / "imu0" / "data.csv"));
  std::size_t imu_rows = 0, missing = 0;
  for (std::string line; std::getline(imu, line);) {
    if (line.empty() || line[0] == '#') continue;
    const TimestampNs t = std::stoll(line.substr(0, line.find(',')));
    if (t < with.front().t_ns) continue;
    ++imu_rows;
    missing += rows.count(t) == 0;
  }
  EXPECT_GT(imu_rows, 1000u);
  EXPECT_EQ(missing, 0u);
}

TEST_F(ReplayCli, PoseRateAddsAPoseAtTheFirstImuSampleOfEveryPeriod) {
  testing::TempDir plain, a, b;
  ASSERT_EQ(replay_into(plain), 0);
  ASSERT_EQ(replay_into(a, {"--pose-rate", "4"}), 0);
  ASSERT_EQ(replay_into(b, {"--pose-rate", "4", "--sequential", "--speed", "50"}), 0);
  for (const char* f : {"filter.tum", "filter_cov.csv", "filter_state.csv"})
    EXPECT_TRUE(read_file(a / f) == read_file(b / f)) << f << " differs (threads, speed)";
  const auto with = read_tum(a / "filter.tum");
  const auto without = read_tum(plain / "filter.tum");
  ASSERT_FALSE(without.empty());
  std::multiset<TimestampNs> times, plain_times;
  for (const auto& r : with) times.insert(r.t_ns);
  for (const auto& r : without) plain_times.insert(r.t_ns);
  // The plain rows are all there; the others are the first IMU sample at or after each
  // multiple of 250 ms (on the session clock), one per period, from the first pose on.
  for (TimestampNs t : plain_times) EXPECT_GE(times.count(t), plain_times.count(t)) << t;
  std::istringstream imu(read_file(std::filesystem::path(session()) / "imu0" / "data.csv"));
  std::vector<TimestampNs> imu_t;
  for (std::string line; std::getline(imu, line);)
    if (!line.empty() && line[0] != '#') imu_t.push_back(std::stoll(line.substr(0, line.find(','))));
  constexpr TimestampNs kPeriod = 250'000'000;
  std::size_t periods = 0, missing = 0;
  for (TimestampNs k = (with.front().t_ns / kPeriod + 1) * kPeriod; k + kPeriod < imu_t.back();
       k += kPeriod) {
    const auto first = std::lower_bound(imu_t.begin(), imu_t.end(), k);
    ++periods;
    missing += times.count(*first) == 0;
  }
  EXPECT_GT(periods, 30u);
  EXPECT_EQ(missing, 0u);
  const std::size_t extra = with.size() - without.size();
  EXPECT_GE(extra + 2, periods);
  EXPECT_LE(extra, periods + 2);
  const auto bad = run({GEOPOSED_BINARY, "replay", session(), "--pose-rate", "-1", "--no-slam"});
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("--pose-rate"), std::string::npos) << bad.err;
}

TEST_F(ReplayCli, BadArgumentsAndSessionsAreNamed) {
  testing::TempDir empty;
  auto r = run({GEOPOSED_BINARY, "replay", (empty / "nothing").string(), "--no-slam"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("nothing"), std::string::npos) << r.err;
  r = run({GEOPOSED_BINARY, "replay", session(), "--speed", "fast"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--speed"), std::string::npos) << r.err;
  r = run({GEOPOSED_BINARY, "replay", session(), "--wait-clients", "2"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--wait-clients"), std::string::npos) << r.err;
}

TEST_F(ReplayCli, ServesPosesOnItsSocketThatEqualFilterTum) {
  // A replay at 3x real time serving its socket, and geoposectl as a client: real
  // processes, as a viewer would use it.
  testing::TempDir dir;
  const std::string sock = (dir / "g.sock").string();
  const std::string script =
      std::string("'") + GEOPOSED_BINARY + "' replay '" + session() +
      "' --no-slam --speed 3 --out '" + (dir / "o").string() + "' --socket '" + sock +
      "' > /dev/null & " + "for i in $(seq 50); do [ -S '" + sock +
      "' ] && break; sleep 0.1; done; '" + GEOPOSECTL_BINARY + "' --socket '" + sock +
      "' watch --json --count 5; rc=$?; wait; exit $rc";
  const auto r = run({"/bin/sh", "-c", script});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto filter = read_tum(dir / "o" / "filter.tum");
  ASSERT_FALSE(filter.empty());
  std::istringstream lines(r.out);
  std::string line;
  int matched = 0;
  while (std::getline(lines, line)) {
    const json pose = json::parse(line);
    if (pose["source"] != "filter" || pose["frame"] != "body") continue;
    const TimestampNs t = pose["t_ns"].get<TimestampNs>();
    const auto it = std::find_if(filter.begin(), filter.end(),
                                 [&](const StampedPose& p) { return p.t_ns == t; });
    ASSERT_NE(it, filter.end()) << "published pose at " << t << " is not in filter.tum";
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(pose["p_W"][i].get<double>(), it->pose.p[i], 1e-6);
    ++matched;
  }
  EXPECT_GE(matched, 1);
  EXPECT_FALSE(std::filesystem::exists(sock)) << "socket not removed at the end";
}

}  // namespace
}  // namespace geoposed
