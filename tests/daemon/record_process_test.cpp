// `geoposed record` as a process on FaultRig's devices (a GNSS pty behind a symlink, fake
// IIO imu0 and mag0 fed through FIFOs in real time): the recording holds exactly what
// was fed and replays; and SIGKILL at random (seeded) moments leaves a session that
// `session info` reads, missing at most the last second of every stream. Every wait is
// on an event (a log line, the player's end, a count) with a bound. Labelled `record`.

#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <random>

#include "child.hpp"
#include "fault_rig.hpp"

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

}  // namespace
}  // namespace geoposed
