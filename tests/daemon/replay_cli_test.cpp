// `geoposed replay` as users and the bench call it: the real executable on a simulated
// session; files written, determinism across runs, threads and speed; signals and
// hostile input (issue 16).

#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "child.hpp"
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
    const auto h = run({GEOPOSED_BINARY, "simulate", "--out", (*dir_ / "h").string(), "--scenario",
                        "smoke", "--seed", "3", "--duration", "12", "--no-camera"});
    ASSERT_EQ(h.exit_code, 0) << h.err;
    make_hostile(*dir_ / "h");
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string session() { return (*dir_ / "s").string(); }
  /// The session without camera, with what issue 16's probe fed in: a pps0 row "100"
  /// first (accepted: it is in order), an IMU row 1e15 ns ahead, NMEA noise that starts
  /// with digits.
  static std::string hostile_session() { return (*dir_ / "h").string(); }
  static void make_hostile(const std::filesystem::path& dir) {
    const auto edit = [](const std::filesystem::path& file,
                         const std::function<void(std::vector<std::string>&)>& change) {
      std::istringstream in(read_file(file));
      std::vector<std::string> lines;
      for (std::string l; std::getline(in, l);) lines.push_back(l);
      change(lines);
      std::string text;
      for (const auto& l : lines) text += l + "\n";
      testing::write_file(file, text);
    };
    edit(dir / "pps0" / "data.csv", [](auto& l) { l.insert(l.begin() + 1, "100"); });
    edit(dir / "imu0" / "data.csv", [](auto& l) {
      std::string& row = l[l.size() / 2];
      const TimestampNs t = std::stoll(row.substr(0, row.find(',')));
      row = std::to_string(t + 1'000'000'000'000'000) + row.substr(row.find(','));
    });
    edit(dir / "gnss0" / "nmea.txt", [](auto& l) {
      l.insert(l.begin() + static_cast<long>(l.size() / 3), "12345 \x13garbage");
      l.insert(l.begin() + static_cast<long>(l.size() / 2), "9000000000000000000 $GP*junk");
    });
  }
  /// `geoposed replay SESSION --out DIR --no-slam EXTRA...`; its exit status.
  static int replay_into(const testing::TempDir& out, std::vector<std::string> extra = {}) {
    std::vector<std::string> argv = {GEOPOSED_BINARY,     "replay",   session(), "--out",
                                     out.path().string(), "--no-slam"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return run(argv).exit_code;
  }
  static testing::TempDir* dir_;
};
testing::TempDir* ReplayCli::dir_ = nullptr;

/// Rows of an ASCII PLY file after its header.
std::size_t ply_vertices(const std::string& text) {
  const auto end = text.find("end_header\n");
  if (end == std::string::npos) return 0;
  return static_cast<std::size_t>(
      std::count(text.begin() + static_cast<long>(end + 11), text.end(), '\n'));
}

TEST_F(ReplayCli, WithSlamWritesKeyframesMapAndTheSlamSummary) {
  testing::TempDir out;
  const auto r = run({GEOPOSED_BINARY, "replay", session(), "--out", out.path().string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json s = json::parse(read_file(out / "summary.json"));
  ASSERT_TRUE(s["slam"].is_object()) << s.dump(2);
  const json& slam = s["slam"];
  EXPECT_GT(slam["frames_tracked"].get<int>(), 0) << slam.dump(2);
  EXPECT_GT(slam["keyframes"].get<int>(), 2);
  EXPECT_EQ(s["keyframes"], slam["keyframes"]);
  EXPECT_EQ(slam["loop_closures"], 0);
  for (const char* t : {"front_end", "tracking", "local_ba", "global_ba"})
    EXPECT_TRUE(slam["timings_s"].contains(t)) << t;
  const auto keyframes = read_tum(out / "keyframes.tum");
  EXPECT_EQ(keyframes.size(), slam["keyframes"].get<std::size_t>());
  const std::string ply = read_file(out / "map.ply");
  EXPECT_EQ(ply.rfind("ply\nformat ascii 1.0\n", 0), 0u);
  EXPECT_EQ(ply_vertices(ply), slam["map_points"].get<std::size_t>());
  EXPECT_GT(ply_vertices(ply), 30u);
  // camera.tum: one row per posed frame, SLAM's where it tracked, the filter's elsewhere.
  EXPECT_EQ(read_tum(out / "camera.tum").size(), s["frames_processed"].get<std::size_t>());
  EXPECT_EQ(slam["camera_rows_slam"].get<std::size_t>() +
                slam["camera_rows_filter"].get<std::size_t>(),
            s["frames_processed"].get<std::size_t>());
  EXPECT_EQ(slam["camera_rows_slam"], slam["frames_tracked"]);

  // camera.tum is the final estimate (the spec), camera_live.tum what a client got: the
  // same frames; every SLAM row re-anchored on a keyframe's final pose (and the maps' first
  // keyframes, which had no SLAM pose live), and a frame that became a keyframe carries
  // exactly that keyframe's final pose.
  const auto final_rows = read_tum(out / "camera.tum");
  const auto live_rows = read_tum(out / "camera_live.tum");
  ASSERT_EQ(final_rows.size(), live_rows.size());
  for (std::size_t i = 0; i < final_rows.size(); ++i)
    ASSERT_EQ(final_rows[i].t_ns, live_rows[i].t_ns) << i;
  EXPECT_GE(slam["camera_rows_reanchored"].get<std::size_t>(),
            slam["camera_rows_slam"].get<std::size_t>());
  EXPECT_LE(slam["camera_rows_reanchored"].get<std::size_t>(),
            slam["camera_rows_slam"].get<std::size_t>() + keyframes.size());
  std::map<std::int64_t, geoposed::Pose> at;
  for (const auto& r : final_rows) at[r.t_ns] = r.pose;
  std::size_t keyframes_found = 0, moved = 0;
  for (const auto& kf : keyframes) {
    const auto it = at.find(kf.t_ns);
    if (it == at.end()) continue;
    ++keyframes_found;
    EXPECT_NEAR((it->second.p - kf.pose.p).norm(), 0.0, 1e-6) << kf.t_ns;
    EXPECT_NEAR(it->second.q.angularDistance(kf.pose.q), 0.0, 1e-6) << kf.t_ns;
  }
  EXPECT_EQ(keyframes_found, keyframes.size());
  for (std::size_t i = 0; i < final_rows.size(); ++i)
    if ((final_rows[i].pose.p - live_rows[i].pose.p).norm() > 1e-6) ++moved;
  EXPECT_GT(moved, 0u) << "the bundle adjustment moved no frame";
}

TEST_F(ReplayCli, WithSlamSameFilesWhateverThreadsOrSpeed) {
  testing::TempDir a, b, c;
  ASSERT_EQ(run({GEOPOSED_BINARY, "replay", session(), "--out", a.path().string()}).exit_code, 0);
  ASSERT_EQ(
      run({GEOPOSED_BINARY, "replay", session(), "--out", b.path().string(), "--sequential"})
          .exit_code,
      0);
  ASSERT_EQ(run({GEOPOSED_BINARY, "replay", session(), "--out", c.path().string(), "--speed",
                 "50"})
                .exit_code,
            0);
  for (const char* f :
       {"filter.tum", "camera.tum", "camera_live.tum", "keyframes.tum", "map.ply", "gnss.tum"}) {
    const std::string ref = read_file(a / f);
    EXPECT_FALSE(ref.empty()) << f;
    EXPECT_TRUE(ref == read_file(b / f)) << f << " differs between threaded and sequential";
    EXPECT_TRUE(ref == read_file(c / f)) << f << " differs with --speed 50";
  }
}

TEST_F(ReplayCli, WithSlamFeedbackSameFilesWhateverThreadsOrSpeed) {
  // slam.feedback: SLAM's poses go back into the filter at t_k + D of sensor time; the
  // fusion side waits for SLAM there, so the threads and the pace change nothing.
  testing::TempDir cfg, a, b, c, off;
  testing::write_file(cfg / "geoposed.yaml",
                      "slam: {feedback: true, feedback_delay_s: 0.3, feedback_period_s: 0.2}\n");
  const std::string config = (cfg / "geoposed.yaml").string();
  const auto replay = [&](const testing::TempDir& out, std::vector<std::string> extra) {
    std::vector<std::string> argv = {GEOPOSED_BINARY, "replay", session(), "--out",
                                     out.path().string()};
    argv.insert(argv.end(), extra.begin(), extra.end());
    const auto r = run(argv);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return r.exit_code == 0;
  };
  ASSERT_TRUE(replay(a, {"--config", config}));
  ASSERT_TRUE(replay(b, {"--config", config, "--sequential"}));
  ASSERT_TRUE(replay(c, {"--config", config, "--speed", "50"}));
  ASSERT_TRUE(replay(off, {}));
  for (const char* f : {"filter.tum", "filter_cov.csv", "camera.tum", "keyframes.tum", "map.ply",
                        "gnss.tum", "filter_state.csv"}) {
    const std::string ref = read_file(a / f);
    EXPECT_FALSE(ref.empty()) << f;
    EXPECT_TRUE(ref == read_file(b / f)) << f << " differs between threaded and sequential";
    EXPECT_TRUE(ref == read_file(c / f)) << f << " differs with --speed 50";
  }
  // The feedback did something: poses reached the filter and changed its track.
  const json fb = json::parse(read_file(a / "summary.json"))["slam"]["feedback"];
  ASSERT_TRUE(fb["enabled"].get<bool>()) << fb.dump(2);
  EXPECT_EQ(fb["mode"], "orientation");
  EXPECT_GT(fb["measurements"].get<int>(), 10) << fb.dump(2);
  EXPECT_GT(fb["skipped_period"].get<int>(), 0) << fb.dump(2);
  EXPECT_GT(fb["applied"].get<int>(), 0) << fb.dump(2);
  EXPECT_EQ(fb["late"], 0);
  EXPECT_EQ(fb["frames"].get<int>(), fb["measurements"].get<int>() +
                                         fb["no_slam_pose"].get<int>() +
                                         fb["skipped_period"].get<int>() +
                                         fb["pending_at_end"].get<int>());
  EXPECT_EQ(json::parse(read_file(a / "summary.json"))["filter_counters"]["pose"]["accepted"],
            fb["applied"]);
  EXPECT_FALSE(read_file(a / "filter.tum") == read_file(off / "filter.tum"));
  EXPECT_EQ(json::parse(read_file(off / "summary.json"))["slam"]["feedback"]["enabled"], false);
}

TEST_F(ReplayCli, WithSlamMissingAndCorruptImagesAreSkippedCountedAndNamed) {
  testing::TempDir dir;
  const auto sim = run({GEOPOSED_BINARY, "simulate", "--out", (dir / "s").string(), "--scenario",
                        "smoke", "--seed", "3", "--duration", "8"});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  std::vector<std::filesystem::path> pngs;
  for (const auto& e : std::filesystem::directory_iterator(dir / "s" / "cam0" / "data"))
    pngs.push_back(e.path());
  std::sort(pngs.begin(), pngs.end());
  ASSERT_GT(pngs.size(), 70u);
  // Late enough that the filter is initialised (only posed frames go to SLAM).
  const std::filesystem::path missing = pngs[55], corrupt = pngs[65];
  std::filesystem::remove(missing);
  testing::write_file(corrupt, "\x89PNG\r\n\x1a\n not really a png");
  const auto r = run({GEOPOSED_BINARY, "replay", (dir / "s").string(), "--out", (dir / "o").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json s = json::parse(read_file(dir / "o" / "summary.json"));
  const json& skipped = s["slam"]["images_skipped"];
  EXPECT_EQ(skipped["missing"], 1) << skipped.dump();
  EXPECT_EQ(skipped["unreadable"], 1) << skipped.dump();
  EXPECT_NE(r.err.find(missing.filename().string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(corrupt.filename().string()), std::string::npos) << r.err;
  EXPECT_EQ(read_tum(dir / "o" / "camera.tum").size(), s["frames_processed"].get<std::size_t>());
}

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

TEST_F(ReplayCli, FusionTraceHasARowPerFixAndChangesNoResultFile) {
  testing::TempDir plain, traced;
  const std::filesystem::path trace = traced / "trace.csv";
  ASSERT_EQ(replay_into(plain), 0);
  ASSERT_EQ(replay_into(traced, {"--fusion-trace", trace.string()}), 0);
  for (const char* f : {"filter.tum", "filter_cov.csv", "filter_state.csv", "gnss.tum"})
    EXPECT_TRUE(read_file(plain / f) == read_file(traced / f)) << f << " changed by the trace";
  std::istringstream in(read_file(trace));
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("#fix_t_ns,filter_t_ns,running,aligned,filter_yaw_deg", 0), 0u) << header;
  const std::size_t columns = std::count(header.begin(), header.end(), ',') + 1;
  std::size_t rows = 0, aligned = 0;
  for (std::string line; std::getline(in, line); ++rows) {
    EXPECT_EQ(static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')) + 1, columns)
        << line;
    std::vector<std::string> f;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) f.push_back(c);
    if (f.size() > 3 && f[3] == "1") ++aligned;
  }
  // One row per GNSS fix the estimator was given (the summary's count), most of them with
  // the filter running and aligned on this calibrated smoke session.
  const json summary = json::parse(read_file(plain / "summary.json"));
  EXPECT_EQ(rows, summary.at("gnss_fixes").get<std::size_t>());
  EXPECT_GT(aligned, rows / 2);
  // A trace that cannot be written is an error naming the file.
  const auto bad = run({GEOPOSED_BINARY, "replay", session(), "--no-slam", "--fusion-trace",
                        "/nonexistent-dir/trace.csv"});
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("/nonexistent-dir/trace.csv"), std::string::npos) << bad.err;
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
    if (!line.empty() && line[0] != '#')
      imu_t.push_back(std::stoll(line.substr(0, line.find(','))));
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
      "' watch --json --count 100; rc=$?; wait; exit $rc";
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
    // Position-only poses before initialisation go to filter_position.csv, not filter.tum.
    if (pose.contains("valid") && !pose["valid"]["orientation"].get<bool>()) continue;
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

// ---------------------------------------------------------------- signals, hostile input

/// Polls `done` until it holds or `timeout_ms` passed (a bound, not a fixed sleep).
bool wait_until(const std::function<bool()>& done, int timeout_ms) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

/// The replay's result files, complete (summary.json is written last).
void expect_results(const std::filesystem::path& out) {
  for (const char* f : {"filter.tum", "filter_cov.csv", "filter_state.csv", "camera.tum",
                        "gnss.tum", "keyframes.tum", "summary.json"})
    EXPECT_TRUE(std::filesystem::exists(out / f)) << f;
  if (std::filesystem::exists(out / "summary.json")) {
    EXPECT_TRUE(json::accept(read_file(out / "summary.json"))) << "summary.json incomplete";
  }
}

TEST_F(ReplayCli, AFarFutureTimestampDoesNotStallAPacedReplayAndSigtermStopsIt) {
  // At --speed 1 the pps0 row "100" used to mean a sleep until the next sample (1000 s
  // on the simulator's clock, 44 years on a real host's), through which SIGTERM did
  // nothing. Now the jump is reported and not waited out, and SIGTERM ends the replay
  // with its results.
  testing::TempDir dir;
  testing::Child replay({GEOPOSED_BINARY, "replay", hostile_session(), "--no-slam", "--speed", "1",
                         "--out", (dir / "out").string()});
  ASSERT_TRUE(
      wait_until([&] { return replay.err().find("not waited out") != std::string::npos; }, 20000))
      << replay.err();
  EXPECT_EQ(replay.stop(SIGTERM, 10000), 0) << replay.err();
  EXPECT_NE(replay.err().find("stopped by a signal (SIGTERM)"), std::string::npos) << replay.err();
  expect_results(dir / "out");
  const json s = json::parse(read_file(dir / "out" / "summary.json"));
  EXPECT_GE(s["pacing_gaps_skipped"].get<int>(), 1);
  EXPECT_LT(s["imu_samples"].get<int>(), 2000);  // stopped, not run to the end (2401)
}

TEST_F(ReplayCli, HostileRowsAreSkippedAsOutliersWithTheSameResultsAtAnySpeed) {
  testing::TempDir a, b;
  const auto r =
      run({GEOPOSED_BINARY, "replay", hostile_session(), "--no-slam", "--out", a.path().string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  {  // paced: must not wait out the jumps (bounded wait: a regression fails, not hangs)
    testing::Child paced({GEOPOSED_BINARY, "replay", hostile_session(), "--no-slam", "--sequential",
                          "--speed", "50", "--out", b.path().string()});
    ASSERT_EQ(paced.wait_exit(60000), 0) << paced.err();
  }
  const json s = json::parse(read_file(a / "summary.json"));
  // One IMU row lost to the spike, not the half of the file after it.
  EXPECT_EQ(s["skipped_rows"]["imu0"]["timestamp outlier"], 1) << s.dump(2);
  EXPECT_FALSE(s["skipped_rows"]["imu0"].contains("timestamp decreases")) << s.dump(2);
  EXPECT_EQ(s["skipped_rows"]["gnss0"]["timestamp outlier"], 1) << s.dump(2);
  EXPECT_EQ(s["skipped_rows"]["gnss0"]["timestamp decreases"], 1) << s.dump(2);
  EXPECT_GT(s["imu_samples"].get<int>(), 2300);  // 12 s at 200 Hz, less one row
  EXPECT_TRUE(s["filter_initialised"].get<bool>());
  EXPECT_EQ(s["pacing_gaps_skipped"], 1);  // the pps0 "100": counted at --speed max too
  for (const char* f : {"filter.tum", "gnss.tum", "filter_cov.csv", "filter_state.csv"})
    EXPECT_TRUE(read_file(a / f) == read_file(b / f)) << f << " differs with --speed 50";
}

/// A replay of the 12 s session at --speed 0.0001 (every 5 ms IMU step is a wait of
/// 50 s) serving a socket; returns once the socket is there (the signals are handled
/// from before it is created), false when it did not come.
bool start_slow_replay(std::optional<testing::Child>& replay, const std::string& session,
                       const testing::TempDir& dir) {
  replay.emplace(std::vector<std::string>{GEOPOSED_BINARY, "replay", session, "--no-slam",
                                          "--speed", "0.0001", "--out", (dir / "out").string(),
                                          "--socket", (dir / "g.sock").string()});
  return wait_until([&] { return std::filesystem::exists(dir / "g.sock"); }, 20000);
}

TEST_F(ReplayCli, SigtermEndsAPacingWaitAtOnce) {
  // --speed 0.0001: every 5 ms IMU step is a wait of 50 s. The warning about the pps0
  // "100" jump comes from the reader thread once it is past it: from then on it is
  // pacing, and the signal must not wait for the sample it waits for.
  testing::TempDir dir;
  testing::Child replay({GEOPOSED_BINARY, "replay", hostile_session(), "--no-slam", "--speed",
                         "0.0001", "--out", (dir / "out").string()});
  ASSERT_TRUE(
      wait_until([&] { return replay.err().find("not waited out") != std::string::npos; }, 20000))
      << replay.err();
  EXPECT_EQ(replay.stop(SIGTERM, 10000), 0) << replay.err();
  expect_results(dir / "out");
}

TEST_F(ReplayCli, SighupAndSigquitStopLikeSigtermSigusrAreIgnored) {
  for (const int sig : {SIGHUP, SIGQUIT}) {
    const std::string name = sig == SIGHUP ? "SIGHUP" : "SIGQUIT";
    testing::TempDir dir;
    std::optional<testing::Child> replay;
    ASSERT_TRUE(start_slow_replay(replay, session(), dir)) << replay->err();
    for (const int usr : {SIGUSR1, SIGUSR2}) {
      const std::string usr_name = usr == SIGUSR1 ? "SIGUSR1" : "SIGUSR2";
      ASSERT_EQ(::kill(replay->pid(), usr), 0);
      EXPECT_TRUE(wait_until(
          [&] { return replay->err().find(usr_name + " ignored") != std::string::npos; }, 10000))
          << replay->err();
    }
    EXPECT_EQ(replay->wait_exit(0), -1) << "killed by SIGUSR1/SIGUSR2: " << replay->err();
    EXPECT_EQ(replay->stop(sig, 10000), 0) << name << ": " << replay->err();
    EXPECT_NE(replay->err().find("stopped by a signal (" + name + ")"), std::string::npos)
        << replay->err();
    expect_results(dir / "out");
    EXPECT_FALSE(std::filesystem::exists(dir / "g.sock")) << name << ": socket left behind";
  }
}

TEST_F(ReplayCli, LayoutNotesAreWarningsAndAStreamFolderWithoutDataIsAnError) {
  testing::TempDir dir;
  const auto simulated = run({GEOPOSED_BINARY, "simulate", "--out", (dir / "s").string(),
                              "--scenario", "smoke", "--duration", "3", "--no-camera"});
  ASSERT_EQ(simulated.exit_code, 0) << simulated.err;
  // --no-camera writes no cam0/ folder at all (it would be an error now).
  EXPECT_FALSE(std::filesystem::exists(dir / "s" / "cam0"));
  EXPECT_EQ(run({GEOPOSED_BINARY, "session", "info", (dir / "s").string()}).exit_code, 0);
  // An unknown key: replayed, with a warning on stderr.
  testing::write_file(dir / "s" / "session.yaml",
                      read_file(dir / "s" / "session.yaml") + "surprise_key: 1\n");
  auto r = run({GEOPOSED_BINARY, "replay", (dir / "s").string(), "--no-slam"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("surprise_key"), std::string::npos) << r.err;
  // imu0/ without data.csv: an error naming the file, for replay and session info.
  std::filesystem::remove(dir / "s" / "imu0" / "data.csv");
  for (const char* cmd : {"replay", "session"}) {
    r = cmd == std::string("replay")
            ? run({GEOPOSED_BINARY, "replay", (dir / "s").string(), "--no-slam"})
            : run({GEOPOSED_BINARY, "session", "info", (dir / "s").string()});
    EXPECT_NE(r.exit_code, 0) << cmd;
    EXPECT_NE(r.err.find("imu0/data.csv"), std::string::npos) << cmd << ": " << r.err;
  }
}

TEST_F(ReplayCli, NanInSessionYamlIsAnErrorNamingFileLineAndKey) {
  testing::TempDir dir;
  const auto simulated = run({GEOPOSED_BINARY, "simulate", "--out", (dir / "s").string(),
                              "--scenario", "smoke", "--duration", "2", "--no-camera"});
  ASSERT_EQ(simulated.exit_code, 0) << simulated.err;
  std::string yaml = read_file(dir / "s" / "session.yaml");
  const std::string key = "latitude_deg: ";
  const auto at = yaml.find(key);
  ASSERT_NE(at, std::string::npos) << yaml;
  yaml.replace(at + key.size(), yaml.find('\n', at) - at - key.size(), ".nan");
  testing::write_file(dir / "s" / "session.yaml", yaml);
  const std::size_t line = 1 + static_cast<std::size_t>(std::count(
                                   yaml.begin(), yaml.begin() + static_cast<long>(at), '\n'));
  for (const char* cmd : {"replay", "session"}) {
    const auto r = cmd == std::string("replay")
                       ? run({GEOPOSED_BINARY, "replay", (dir / "s").string(), "--no-slam"})
                       : run({GEOPOSED_BINARY, "session", "info", (dir / "s").string()});
    EXPECT_NE(r.exit_code, 0) << cmd;
    EXPECT_NE(r.err.find("session.yaml:" + std::to_string(line)), std::string::npos)
        << cmd << ": " << r.err;
    EXPECT_NE(r.err.find("origin.latitude_deg"), std::string::npos) << cmd << ": " << r.err;
  }
}

}  // namespace
}  // namespace geoposed
