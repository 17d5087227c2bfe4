// `geoposed record` as a process on FaultRig's devices (a GNSS pty behind a symlink, fake
// IIO imu0 and mag0 fed through FIFOs in real time): the recording holds exactly what
// was fed and replays; and SIGKILL at random (seeded) moments leaves a session that
// `session info` reads, missing at most the last second of every stream. And the
// service's own recorder (`geoposed run` + `geoposectl record start|stop`): it records
// what was fed while the service publishes, its replay's filter track equals the one the
// service published, bad requests are refused with exit 1, a disk error ends the
// recording and not the service. Every wait is on an event (a log line, the player's
// end, a count) with a bound. Labelled `record`.

#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <thread>

#include "child.hpp"
#include "fault_rig.hpp"
#include "geoposed/client.hpp"
#include "geoposed/core/tum.hpp"
#include "run.hpp"
#include "socket_wait.hpp"

namespace geoposed {
namespace {

using namespace geoposed::testing;
using nlohmann::json;

/// Waits up to timeout_ms for `text` in the child's stderr.
bool wait_for_log(Child& c, const std::string& text, int timeout_ms) {
  const std::int64_t end = monotonic_now_ns() + std::int64_t{timeout_ms} * 1'000'000;
  while (c.err().find(text) == std::string::npos) {
    if (monotonic_now_ns() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

json session_info(const fs::path& dir, int* exit_code = nullptr) {
  const auto r = run({GEOPOSED_BINARY, "session", "info", dir.string()});
  if (exit_code) *exit_code = r.exit_code;
  if (r.exit_code != 0) return json{{"error", r.err}};
  return json::parse(r.out);
}

std::uint64_t samples(const json& info, const char* stream) {
  if (!info.contains("streams") || !info["streams"].contains(stream)) return 0;
  return info["streams"][stream]["samples"].get<std::uint64_t>();
}

class RecordProcess : public ::testing::Test {
 protected:
  void SetUp() override { ::signal(SIGPIPE, SIG_IGN); }
  void prepare(int duration_s) {
    std::string error;
    ASSERT_TRUE(rig_.prepare(duration_s, error)) << error;
    write_file(rig_.dir() / "geoposed.yaml", rig_.config("info"));
  }
  /// Starts `geoposed record` into `out` and waits until its GNSS port is open.
  std::unique_ptr<Child> start_recorder(const fs::path& out) {
    auto c = std::make_unique<Child>(std::vector<std::string>{
        GEOPOSED_BINARY, "record", "--config", (rig_.dir() / "geoposed.yaml").string(), "--out",
        out.string()});
    EXPECT_TRUE(wait_for_log(*c, "recording gnss0 imu0 mag0 into", 15000)) << c->err();
    EXPECT_TRUE(wait_for_log(*c, "gnss: " + rig_.link().string() + " open", 5000)) << c->err();
    return c;
  }
  FaultRig rig_;
};

// Fed for the whole (8 s) session, stopped with SIGTERM: the counters, `session info`
// and what the rig wrote agree row for row, and `geoposed replay` runs on the recording.
TEST_F(RecordProcess, RecordingHoldsWhatWasFedAndReplays) {
  prepare(8);
  const fs::path out = rig_.dir() / "rec";
  auto rec = start_recorder(out);
  rig_.start();
  ASSERT_TRUE(rig_.wait_finished(20000));
  const std::size_t imu = rig_.fed(0).size(), mag = rig_.fed(1).size(),
                    nmea = rig_.fed(2).size();
  ASSERT_GT(imu, 1000u);
  ASSERT_GT(mag, 100u);
  ASSERT_GT(nmea, 20u);
  // Everything fed is on disk within a flush period (bounded wait on the counts).
  json info;
  for (int i = 0; i < 100; ++i) {
    info = session_info(out);
    if (samples(info, "imu0") == imu && samples(info, "mag0") == mag &&
        samples(info, "gnss0") == nmea)
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_EQ(samples(info, "imu0"), imu) << info.dump();
  EXPECT_EQ(samples(info, "mag0"), mag);
  EXPECT_EQ(samples(info, "gnss0"), nmea);
  ASSERT_EQ(rec->stop(SIGTERM), 0) << rec->err();
  const auto line = rec->read_line(5000);
  ASSERT_TRUE(line) << rec->err();
  const json summary = json::parse(*line);
  EXPECT_TRUE(summary["ok"].get<bool>());
  EXPECT_EQ(summary["streams"]["imu0"]["rows"].get<std::size_t>(), imu);
  EXPECT_EQ(summary["streams"]["mag0"]["rows"].get<std::size_t>(), mag);
  EXPECT_EQ(summary["streams"]["gnss0"]["rows"].get<std::size_t>(), nmea);
  EXPECT_EQ(summary["dropped"].get<std::size_t>(), 0u);
  EXPECT_EQ(summary["origin_source"], "config");

  info = session_info(out);
  for (const char* s : {"imu0", "mag0", "gnss0"}) EXPECT_EQ(info["streams"][s]["skipped"], 0) << s;
  EXPECT_EQ(samples(info, "imu0"), imu);
  EXPECT_NE(info["origin"], nullptr);
  // The recorded stamps are the ones fed.
  EXPECT_EQ(info["streams"]["imu0"]["first_ns"].get<std::int64_t>(), rig_.fed(0).front());
  EXPECT_EQ(info["streams"]["imu0"]["last_ns"].get<std::int64_t>(), rig_.fed(0).back());

  const auto replay = run({GEOPOSED_BINARY, "replay", out.string(), "--out",
                           (rig_.dir() / "replayed").string(), "--no-slam"});
  ASSERT_EQ(replay.exit_code, 0) << replay.err;
  const json rs = json::parse(read_file(rig_.dir() / "replayed/summary.json"));
  EXPECT_EQ(rs["imu_samples"].get<std::size_t>(), imu);
  EXPECT_GT(rs["gnss_fixes"].get<std::size_t>(), 3u);
  EXPECT_GT(read_file(rig_.dir() / "replayed/filter.tum").size(), 1000u);
}

// A full disk (/dev/full behind imu0/data.csv): the recording stops by itself with the
// error naming the file, the counters say so, exit status 1. And an --out that holds a
// session already is refused before any device is opened.
TEST_F(RecordProcess, WriteErrorStopsTheRecordingWithExitOne) {
  prepare(10);
  const fs::path out = rig_.dir() / "full";
  fs::create_directories(out / "imu0");
  fs::create_symlink("/dev/full", out / "imu0/data.csv");
  auto rec = start_recorder(out);
  rig_.start();
  const auto line = rec->read_line(15000);  // the counters, printed as it stops
  ASSERT_TRUE(line) << rec->err();
  ASSERT_EQ(rec->wait_exit(5000), 1) << rec->err();
  EXPECT_NE(rec->err().find("imu0/data.csv: write failed: No space left on device"),
            std::string::npos)
      << rec->err();
  const json summary = json::parse(*line);
  EXPECT_FALSE(summary["ok"].get<bool>());
  EXPECT_EQ(summary["stopped_by"], "write error");
  EXPECT_NE(summary["error"].get<std::string>().find("imu0/data.csv"), std::string::npos);

  const auto again = run({GEOPOSED_BINARY, "record", "--config",
                          (rig_.dir() / "geoposed.yaml").string(), "--out", out.string()});
  EXPECT_EQ(again.exit_code, 1);
  EXPECT_NE(again.err.find((out / "session.yaml").string() + ": exists"), std::string::npos)
      << again.err;
}

/// The newest of `fed` at or before `t` and at or after `from`; 0 when none.
std::int64_t newest(const std::vector<std::int64_t>& fed, std::int64_t from, std::int64_t t) {
  std::int64_t n = 0;
  for (std::int64_t f : fed)
    if (f >= from && f <= t) n = std::max(n, f);
  return n;
}

// 20 recorders in a row on the same live devices, each SIGKILLed at a random moment
// (seeded) 0.3-2 s after it started: `session info` succeeds on every result, and every
// stream holds everything fed to it up to one second before the kill (for IMU and
// magnetometer: every record in between, by its stamp; for NMEA, whose receive times are
// the recorder's, the last line fed before then). At most a truncated last row is skipped.
TEST_F(RecordProcess, SigkillLosesAtMostTheLastSecond) {
  prepare(60);
  rig_.start();
  std::mt19937 rng(14);
  std::uniform_int_distribution<int> delay_ms(300, 2000);
  int checked = 0, truncated = 0;
  double worst_loss_s = 0;  // kill time minus a stream's last recorded time
  for (int trial = 0; trial < 20; ++trial) {
    const fs::path out = rig_.dir() / ("kill" + std::to_string(trial));
    auto rec = start_recorder(out);
    const std::int64_t started = monotonic_now_ns();
    const int wait = delay_ms(rng);
    // The random kill moment being injected (not an event to wait for).
    std::this_thread::sleep_for(std::chrono::milliseconds(wait));
    const std::int64_t killed = monotonic_now_ns();
    EXPECT_EQ(rec->stop(SIGKILL), 128 + SIGKILL);
    int code = -1;
    const json info = session_info(out, &code);
    ASSERT_EQ(code, 0) << "trial " << trial << ": " << info.dump();
    const std::int64_t required = killed - 1'000'000'000;  // everything fed before this
    for (const auto& [name, kind] :
         std::vector<std::pair<std::string, int>>{{"imu0", 0}, {"mag0", 1}, {"gnss0", 2}}) {
      json s;  // null when the stream is absent
      if (info["streams"].contains(name)) s = info["streams"][name];
      if (!s.is_null()) {
        for (const auto& r : s["skipped_by_reason"].items())
          EXPECT_EQ(r.key(), "truncated row") << "trial " << trial << " " << name;
      }
      if (!s.is_null() && !s["last_ns"].is_null())
        worst_loss_s = std::max(worst_loss_s, (killed - s["last_ns"].get<std::int64_t>()) * 1e-9);
      truncated += !s.is_null() && s["skipped_by_reason"].contains("truncated row");
      const std::vector<std::int64_t> fed = rig_.fed(kind);
      const std::int64_t need = newest(fed, started, required);
      if (need == 0) continue;  // nothing fed more than 1 s before the kill
      ++checked;
      ASSERT_FALSE(s.is_null() || s["last_ns"].is_null())
          << "trial " << trial << " " << name << " (killed after " << wait << " ms)";
      EXPECT_GE(s["last_ns"].get<std::int64_t>(), need)
          << "trial " << trial << " " << name << ": lost "
          << (need - s["last_ns"].get<std::int64_t>()) * 1e-9 << " s more than 1 s";
      if (kind == 2) continue;  // NMEA: stale lines from the pty's buffer come in too
      const std::int64_t first = s["first_ns"].get<std::int64_t>();
      const auto in_window = static_cast<std::uint64_t>(std::count_if(
          fed.begin(), fed.end(), [&](std::int64_t f) { return f >= first && f <= need; }));
      EXPECT_GE(s["samples"].get<std::uint64_t>(), in_window)
          << "trial " << trial << " " << name << ": rows missing";
    }
  }
  std::cerr << "sigkill: " << checked << " stream checks, " << truncated
            << " truncated last rows, worst loss " << worst_loss_s << " s\n";
  EXPECT_GT(checked, 20);  // most trials had something to lose
  rig_.stop();
}

// ---------------------------------------------------------------- the service's recorder

/// The body poses the service publishes, collected on a thread from a pose-socket client
/// subscribed to every pose, until the server closes the connection.
class PoseCollector {
 public:
  explicit PoseCollector(const std::string& socket)
      : client_(Client::connect(socket)), thread_([this] { loop(); }) {}
  ~PoseCollector() {
    stop_ = true;
    thread_.join();
  }
  std::map<std::int64_t, Pose> poses() {
    std::lock_guard lock(mutex_);
    return poses_;
  }
  std::uint64_t dropped() const { return dropped_; }
  /// Waits up to timeout_ms for the server to close the connection.
  bool wait_closed(int timeout_ms) {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, std::chrono::milliseconds(timeout_ms), [&] { return closed_; });
  }

 private:
  void loop() {
    client_.subscribe({v1::STREAM_POSE});
    while (!stop_) {
      std::optional<v1::Envelope> e;
      try {
        e = client_.next(100);
      } catch (const ClientError&) {
        break;
      }
      if (!e) {
        if (client_.closed()) break;
        continue;
      }
      if (e->has_drop_notice()) dropped_ += e->drop_notice().dropped();
      if (!e->has_pose() || e->pose().frame() != v1::FRAME_BODY) continue;
      const v1::Pose& m = e->pose();
      Pose p;
      p.p = Eigen::Vector3d(m.p_w().x(), m.p_w().y(), m.p_w().z());
      p.q = Eigen::Quaterniond(m.q_w_frame().w(), m.q_w_frame().x(), m.q_w_frame().y(),
                               m.q_w_frame().z());
      std::lock_guard lock(mutex_);
      poses_[m.t_ns()] = p;
    }
    std::lock_guard lock(mutex_);
    closed_ = true;
    cv_.notify_all();
  }

  Client client_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> dropped_{0};
  std::mutex mutex_;
  std::condition_variable cv_;
  std::map<std::int64_t, Pose> poses_;  // under mutex_
  bool closed_ = false;                 // under mutex_
  std::thread thread_;
};

class ServiceRecording : public RecordProcess {
 protected:
  /// `geoposed run` on the rig's devices with a `record:` section; waits until it listens.
  std::unique_ptr<Child> start_service(int duration_s, const std::string& record_section) {
    std::string error;
    EXPECT_TRUE(rig_.prepare(duration_s, error)) << error;
    write_file(rig_.dir() / "geoposed.yaml", rig_.config("info") + record_section);
    auto c = std::make_unique<Child>(std::vector<std::string>{
        GEOPOSED_BINARY, "run", "--config", (rig_.dir() / "geoposed.yaml").string()});
    EXPECT_TRUE(wait_for_listening(rig_.socket(), 15000)) << c->err();
    EXPECT_TRUE(wait_for_log(*c, "gnss: " + rig_.link().string() + " open", 5000)) << c->err();
    return c;
  }
  RunResult ctl(std::vector<std::string> args) {
    args.insert(args.begin(), {GEOPOSECTL_BINARY, "--socket", rig_.socket()});
    return run(args);
  }
  json status() {
    const RunResult r = ctl({"status", "--json"});
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return r.exit_code == 0 ? json::parse(r.out) : json::object();
  }
  /// Waits up to timeout_ms for `done(status)`; returns the last status.
  json wait_status(const std::function<bool(const json&)>& done, int timeout_ms) {
    const std::int64_t end = monotonic_now_ns() + std::int64_t{timeout_ms} * 1'000'000;
    json st = status();
    while (!done(st) && monotonic_now_ns() < end) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      st = status();
    }
    return st;
  }
  static std::uint64_t rows(const json& recording, const char* stream) {
    if (!recording.contains("streams") || !recording["streams"].contains(stream)) return 0;
    return recording["streams"][stream]["rows"].get<std::uint64_t>();
  }
};

/// The rotation angle between two orientations [deg].
double angle_deg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return Eigen::AngleAxisd(a.normalized().conjugate() * b.normalized()).angle() * 180.0 / M_PI;
}

// The acceptance of issue 14's service side: a running service records on request
// (geoposectl record start/stop) exactly what was fed while it publishes, status shows
// the recording, bad requests get exit 1 and a reason; the replay of the recording
// (--no-slam, body poses at every IMU sample as `run` publishes them) gives the filter
// track the service published, within 1 mm and 0.01 deg, except at the rare pose a
// magnetometer sample arrived behind (the contract, below).
TEST_F(ServiceRecording, RecordsOnRequestAndTheReplayMatchesTheLiveTrack) {
  const fs::path recs = rig_.dir() / "recs", out = rig_.dir() / "live";
  auto server = start_service(8, "record: {directory: " + recs.string() + "}\n");
  PoseCollector collector(rig_.socket());

  RunResult r = ctl({"record", "stop"});  // nothing to stop yet
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("record stop: not recording"), std::string::npos) << r.err;
  json st = wait_status([](const json& s) { return s.contains("recording"); }, 5000);
  ASSERT_TRUE(st.contains("recording")) << st.dump();
  EXPECT_FALSE(st["recording"]["active"].get<bool>());

  r = ctl({"record", "start", "--out", out.string(), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err << server->err();
  json reply = json::parse(r.out);
  EXPECT_TRUE(reply["ok"].get<bool>());
  EXPECT_EQ(reply["recording"]["directory"], out.string());
  EXPECT_TRUE(reply["recording"]["active"].get<bool>());
  r = ctl({"record", "start"});  // one at a time
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("already recording into " + out.string()), std::string::npos) << r.err;

  rig_.start();  // the devices deliver only now: the recording holds all the filter got
  ASSERT_TRUE(rig_.wait_finished(30000));
  const std::size_t imu = rig_.fed(0).size(), mag = rig_.fed(1).size(),
                    nmea = rig_.fed(2).size();
  ASSERT_GT(imu, 1000u);
  st = wait_status(
      [&](const json& s) {
        return s.contains("recording") && rows(s["recording"], "imu0") == imu &&
               rows(s["recording"], "mag0") == mag && rows(s["recording"], "gnss0") == nmea;
      },
      10000);
  EXPECT_TRUE(st["recording"]["active"].get<bool>()) << st.dump();
  EXPECT_EQ(st["recording"]["directory"], out.string());
  EXPECT_EQ(rows(st["recording"], "imu0"), imu) << st.dump();
  EXPECT_EQ(rows(st["recording"], "gnss0"), nmea);
  // Equal inputs: the pipeline dropped nothing the recording holds.
  for (const char* s : {"imu0", "mag0", "gnss0"})
    EXPECT_EQ(st["sensors"][s]["dropped"].get<std::uint64_t>(), 0u) << s << st.dump();

  r = ctl({"record", "stop", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  reply = json::parse(r.out);
  EXPECT_FALSE(reply["recording"]["active"].get<bool>());
  EXPECT_EQ(reply["recording"]["stopped_by"], "request");
  EXPECT_EQ(rows(reply["recording"], "imu0"), imu);
  EXPECT_EQ(rows(reply["recording"], "mag0"), mag);
  EXPECT_EQ(rows(reply["recording"], "gnss0"), nmea);
  EXPECT_EQ(reply["recording"]["dropped"].get<std::uint64_t>(), 0u);
  r = ctl({"record", "start", "--out", out.string()});  // it holds a session now
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find((out / "session.yaml").string() + ": exists"), std::string::npos) << r.err;
  r = ctl({"record", "stop"});
  EXPECT_EQ(r.exit_code, 1);

  ASSERT_EQ(server->stop(SIGTERM), 0) << server->err();
  ASSERT_TRUE(collector.wait_closed(10000));
  EXPECT_EQ(collector.dropped(), 0u);
  r = ctl({"record", "start"});  // no service
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("cannot connect"), std::string::npos) << r.err;

  const json info = session_info(out);
  EXPECT_EQ(samples(info, "imu0"), imu) << info.dump();
  EXPECT_EQ(samples(info, "gnss0"), nmea);
  const fs::path replayed = rig_.dir() / "replayed";
  const auto rp = run({GEOPOSED_BINARY, "replay", out.string(), "--out", replayed.string(),
                       "--no-slam", "--imu-poses"});
  ASSERT_EQ(rp.exit_code, 0) << rp.err;
  const std::map<std::int64_t, Pose> live = collector.poses();
  const std::vector<StampedPose> track = read_tum(replayed / "filter.tum");
  std::set<std::int64_t> replay_t;
  for (const StampedPose& p : track) replay_t.insert(p.t_ns);
  std::size_t live_only = 0;
  std::int64_t first_live_only = 0, last_live_only = 0;
  for (const auto& [t, p] : live)
    if (!replay_t.count(t)) {
      if (live_only++ == 0) first_live_only = t;
      last_live_only = t;
    }
  // Per common pose, in time order: equal (beyond filter.tum's 9 decimals, 0.5 nm per
  // axis, a pose that is not the same), within the target, or off it.
  std::size_t both = 0, differing = 0, off_target = 0, off_runs_unended = 0;
  std::string differ_times;
  double worst_m = 0, worst_deg = 0;
  std::int64_t worst_t = 0;
  bool in_off_run = false, last_equal = false;
  for (const StampedPose& p : track) {
    const auto it = live.find(p.t_ns);
    if (it == live.end()) continue;
    ++both;
    const double d = (it->second.p - p.pose.p).norm(), a = angle_deg(it->second.q, p.pose.q);
    const bool equal = d <= 1e-8 && a <= 1e-6;
    if (!equal && differing++ < 5) differ_times += " " + std::to_string(p.t_ns);
    if (d > 1e-3 || a > 0.01) {
      ++off_target;
      in_off_run = true;
    } else if (equal) {
      in_off_run = false;
    }
    last_equal = equal;
    if (d > worst_m) worst_t = p.t_ns;
    worst_m = std::max(worst_m, d);
    worst_deg = std::max(worst_deg, a);
  }
  off_runs_unended += in_off_run;
  std::cerr << "live vs replay: " << both << " poses in both (live " << live.size()
            << "), worst " << worst_m * 1e3 << " mm (at " << worst_t << "), " << worst_deg
            << " deg; " << off_target << " beyond 1 mm / 0.01 deg; " << live_only
            << " live poses not in filter.tum (" << first_live_only << " .. " << last_live_only
            << "), filter.tum " << track.size() << " rows from "
            << (track.empty() ? 0 : track.front().t_ns) << "; " << differing
            << " poses differ beyond the file's precision (" << differ_times << " )\n";
  EXPECT_GT(both, live.size() * 9 / 10);  // the track at the IMU rate
  // The contract (docs/recording.md, "Live versus replay"): the replay is the published
  // track except at a pose published while a magnetometer sample it uses was still behind
  // it in the fusion queue (stamped earlier, arrived later: a loaded machine's driver
  // thread). The estimator applies that sample at its own time, so the poses after it
  // are equal again. So: within the target on all but 1 % of the poses, every pose off
  // it followed by an equal one (an arrival-order difference does not carry on), the
  // last one equal, and none far off (ArrivalOrder's worst: 3.7 mm / 0.58 deg).
  EXPECT_LE(off_target, both / 100) << "poses beyond 1 mm / 0.01 deg";
  EXPECT_EQ(off_runs_unended, 0u) << "a difference that did not end before the track did";
  EXPECT_TRUE(last_equal);
  EXPECT_LE(worst_m, 0.02);
  EXPECT_LE(worst_deg, 1.0);
}

// A full disk (/dev/full behind imu0/data.csv) ends the service's recording: the error
// names the file in the log and in status, and the service goes on publishing poses.
TEST_F(ServiceRecording, ADiskErrorEndsTheRecordingAndTheServiceGoesOn) {
  auto server = start_service(8, "record: {}\n");
  PoseCollector collector(rig_.socket());
  const fs::path out = rig_.dir() / "full";
  fs::create_directories(out / "imu0");
  fs::create_symlink("/dev/full", out / "imu0/data.csv");
  RunResult r = ctl({"record", "start", "--out", out.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  rig_.start();
  const json st = wait_status(
      [](const json& s) {
        return s.contains("recording") && s["recording"].value("stopped_by", "") != "";
      },
      15000);
  ASSERT_TRUE(st.contains("recording")) << st.dump();
  EXPECT_FALSE(st["recording"]["active"].get<bool>()) << st.dump();
  ASSERT_EQ(st["recording"].value("stopped_by", ""), "write error") << st.dump();
  EXPECT_NE(st["recording"]["error"].get<std::string>().find(
                "imu0/data.csv: write failed: No space left on device"),
            std::string::npos)
      << st.dump();
  EXPECT_TRUE(wait_for_log(*server, "ended by a write error", 5000)) << server->err();
  // The service goes on: poses keep coming after the error.
  const std::size_t before = collector.poses().size();
  ASSERT_TRUE(rig_.wait_finished(30000));
  const std::size_t after = collector.poses().size();
  EXPECT_GT(after, before + 200) << before << " poses before the error was seen";
  r = ctl({"record", "stop"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("not recording (the last recording"), std::string::npos) << r.err;
  EXPECT_EQ(server->stop(SIGTERM), 0) << server->err();
}

}  // namespace
}  // namespace geoposed
