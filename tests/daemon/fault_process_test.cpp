// Fault injection end to end (issue 16): a real `geoposed run` child on FaultRig's devices
// (a GNSS pty behind a udev-style symlink, fake IIO devices), with a well-behaved pose
// client watching throughout. Every wait is on an observable event (a message on the
// socket, a log line, a status counter) with a bound; every test fails if the recovery it
// names breaks. Labelled `fault` (ctest -L fault).

#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <condition_variable>
#include <ctime>
#include <cstring>
#include <nlohmann/json.hpp>
#include <regex>

#include "child.hpp"
#include "fault_rig.hpp"
#include "socket_wait.hpp"
#include "geoposed/client.hpp"
#include "geoposed/proto/framing.hpp"

namespace geoposed {
namespace {

using namespace geoposed::testing;
using nlohmann::json;

/// A pose client on its own thread: subscribed to every published stream (so that any
/// sequence gap is a loss), it records what arrives and checks that sequence numbers
/// only skip where a DropNotice says frames were dropped.
class Watcher {
 public:
  struct Seen {
    std::int64_t rx_ns = 0;  // when it arrived (CLOCK_MONOTONIC)
    bool fix = false;        // a GNSS fix, else a pose
    std::int64_t t_ns = 0;
    std::int64_t utc_unix_ns = 0;  // fixes: 0 when unknown
    bool initialised = false;
  };
  explicit Watcher(const std::string& socket)
      : client_(Client::connect(socket)), thread_([this] { loop(); }) {}
  ~Watcher() {
    stop_ = true;
    thread_.join();
  }

  /// Waits up to timeout_ms for `pred` over everything seen so far.
  bool wait(const std::function<bool(const std::vector<Seen>&)>& pred, int timeout_ms) {
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, std::chrono::milliseconds(timeout_ms), [&] { return pred(seen_); });
  }
  std::vector<Seen> seen() {
    std::lock_guard<std::mutex> lock(mutex_);
    return seen_;
  }
  std::uint64_t unexplained_gaps() const { return unexplained_; }
  std::uint64_t dropped() const { return dropped_total_; }
  std::uint64_t out_of_order() const { return out_of_order_; }
  std::string error() {
    std::lock_guard<std::mutex> lock(mutex_);
    return error_;
  }

  static std::function<bool(const std::vector<Seen>&)> poses_after(std::int64_t t, int n) {
    return [t, n](const std::vector<Seen>& v) {
      int k = 0;
      for (const Seen& s : v) k += !s.fix && s.initialised && s.t_ns > t;
      return k >= n;
    };
  }
  static std::function<bool(const std::vector<Seen>&)> fixes_after(std::int64_t t, int n) {
    return [t, n](const std::vector<Seen>& v) {
      int k = 0;
      for (const Seen& s : v) k += s.fix && s.t_ns > t;
      return k >= n;
    };
  }

 private:
  void loop() {
    try {
      client_.subscribe({v1::STREAM_POSE, v1::STREAM_CAMERA_POSE, v1::STREAM_GNSS,
                         v1::STREAM_KEYFRAME, v1::STREAM_CALIBRATION});
      std::uint64_t last = 0, pending = 0;
      std::int64_t last_pose_t = 0;
      while (!stop_) {
        const auto env = client_.next(100);
        if (!env) {
          if (client_.closed()) throw ClientError("the server closed the connection");
          continue;
        }
        if (env->has_drop_notice()) {
          pending += env->drop_notice().dropped();
          dropped_total_ += env->drop_notice().dropped();
          continue;
        }
        if (env->sequence() == 0) continue;  // per-connection (latched) messages
        if (last) {
          if (env->sequence() <= last) ++out_of_order_;
          const std::uint64_t gap = env->sequence() > last ? env->sequence() - last - 1 : 0;
          if (gap > pending) unexplained_ += gap - pending;
        }
        pending = 0;
        last = env->sequence();
        Seen s;
        s.rx_ns = monotonic_now_ns();
        if (env->has_gnss_fix()) {
          s.fix = true;
          s.t_ns = env->gnss_fix().t_ns();
          if (env->gnss_fix().has_utc_unix_ns()) s.utc_unix_ns = env->gnss_fix().utc_unix_ns();
        } else if (env->has_pose()) {
          s.t_ns = env->pose().t_ns();
          s.initialised = env->pose().initialised();
          if (s.initialised && env->pose().frame() == v1::FRAME_BODY) {
            if (s.t_ns <= last_pose_t) ++out_of_order_;
            last_pose_t = s.t_ns;
          }
        } else {
          continue;
        }
        std::lock_guard<std::mutex> lock(mutex_);
        seen_.push_back(s);
        cv_.notify_all();
      }
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(mutex_);
      error_ = e.what();
      cv_.notify_all();
    }
  }

  Client client_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<Seen> seen_;
  std::string error_;
  std::atomic<std::uint64_t> unexplained_{0}, dropped_total_{0}, out_of_order_{0};
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

/// Waits up to timeout_ms for `text` in the child's stderr after position `from`.
bool wait_for_log(Child& c, const std::string& text, int timeout_ms, std::size_t from = 0) {
  for (int i = 0; i < timeout_ms / 20; ++i) {
    if (c.err().find(text, from) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return c.err().find(text, from) != std::string::npos;
}

json status(const std::string& socket) {
  const auto r = run({GEOPOSECTL_BINARY, "--socket", socket, "status", "--json"});
  if (r.exit_code != 0) return json{{"error", r.err}};
  return json::parse(r.out);
}

std::uint64_t sensor(const json& st, const char* name, const char* key) {
  if (!st.contains("sensors") || !st["sensors"].contains(name)) return 0;
  return st["sensors"][name][key].get<std::uint64_t>();
}

/// A connected Unix stream socket (-1 on failure).
int connect_unix(const std::string& path) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::strncpy(a.sun_path, path.c_str(), sizeof a.sun_path - 1);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

/// Reads until EOF, up to timeout_ms; true when the peer closed.
bool reads_to_eof(int fd, int timeout_ms) {
  char buf[4096];
  const std::int64_t end = monotonic_now_ns() + std::int64_t{timeout_ms} * 1'000'000;
  while (monotonic_now_ns() < end) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) continue;
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n == 0 || (n < 0 && errno == ECONNRESET)) return true;
    if (n < 0 && errno != EINTR && errno != EAGAIN) return true;
  }
  return false;
}

class FaultProcess : public ::testing::Test {
 protected:
  void SetUp() override {
    ::signal(SIGPIPE, SIG_IGN);
    std::string error;
    ASSERT_TRUE(rig_.prepare(40, error)) << error;
    write_file(rig_.dir() / "geoposed.yaml", rig_.config("info"));
  }
  /// Starts the daemon and the player, and waits for initialised poses and fixes.
  void start() {
    server_.emplace(std::vector<std::string>{GEOPOSED_BINARY, "run", "--config",
                                             (rig_.dir() / "geoposed.yaml").string()});
    ASSERT_TRUE(testing::wait_for_listening(rig_.socket(), 15000)) << server_->err();
    rig_.start();
    watcher_.emplace(rig_.socket());
    ASSERT_TRUE(watcher_->wait(Watcher::poses_after(0, 20), 15000))
        << watcher_->error() << server_->err();
    ASSERT_TRUE(watcher_->wait(Watcher::fixes_after(0, 2), 10000))
        << watcher_->error() << server_->err();
  }
  /// The watcher saw every message in order, and the daemon is still running.
  void expect_clean() {
    EXPECT_EQ(watcher_->error(), "");
    EXPECT_EQ(watcher_->unexplained_gaps(), 0u) << "sequence gaps without a DropNotice";
    EXPECT_EQ(watcher_->out_of_order(), 0u);
    EXPECT_EQ(server_->wait_exit(0), -1) << server_->err();
  }
  void TearDown() override {
    watcher_.reset();
    if (server_) {
      EXPECT_EQ(server_->stop(SIGTERM), 0) << server_->err();
    }
    rig_.stop();
  }
  FaultRig rig_;
  std::optional<Child> server_;
  std::optional<Watcher> watcher_;
};

// Unplugged for 3.5 s, replugged at the same path through the symlink: fixes resume
// within 2 s of the replug; poses go on throughout. The driver's retries back off
// meanwhile: with the former 5 s cap (attempts 0.1, 0.2, 0.4, 0.8, 1.6, 3.2, 6.4 s after
// the loss) the next attempt came 2.9 s after this replug.
TEST_F(FaultProcess, GnssUnplugReplugFixesResumeWithinTwoSeconds) {
  start();
  rig_.unplug();
  const std::int64_t unplugged = monotonic_now_ns();
  ASSERT_TRUE(wait_for_log(*server_, "lost (", 5000)) << server_->err();
  // IMU poses go on while the receiver is away.
  EXPECT_TRUE(watcher_->wait(Watcher::poses_after(unplugged + 1'000'000'000, 20), 5000));
  while (monotonic_now_ns() < unplugged + 3'500'000'000)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));  // the outage being injected
  ASSERT_TRUE(rig_.replug());
  const std::int64_t replugged = monotonic_now_ns();
  ASSERT_TRUE(watcher_->wait(Watcher::fixes_after(replugged, 1), 10000)) << server_->err();
  std::int64_t first = 0;
  for (const auto& s : watcher_->seen())
    if (s.fix && s.t_ns > replugged && !first) first = s.rx_ns;
  const double recovery_s = static_cast<double>(first - replugged) * 1e-9;
  std::cerr << "gnss replug: first fix on the socket " << recovery_s << " s after the replug\n";
  EXPECT_LT(recovery_s, 2.0) << server_->err();
  EXPECT_NE(server_->err().find("gnss: " + rig_.link().string() + " open"), std::string::npos);
  expect_clean();
}

// Random bytes at full speed into the serial line for 2 s: fused poses keep coming, the
// garbage is counted in gnss0's errors, and fixes come back when it stops.
TEST_F(FaultProcess, GnssGarbageFloodIsCountedWhilePosesGoOn) {
  start();
  const std::uint64_t errors_before = sensor(status(rig_.socket()), "gnss0", "errors");
  const std::int64_t begin = monotonic_now_ns();
  const std::uint64_t bytes = rig_.garbage(2'000'000'000);
  const std::int64_t end = monotonic_now_ns();
  EXPECT_TRUE(watcher_->wait(Watcher::poses_after(end, 1), 5000));  // the window's poses are in
  int poses = 0;
  for (const auto& s : watcher_->seen())
    poses += !s.fix && s.initialised && s.t_ns > begin && s.t_ns < end;
  std::cerr << "garbage: " << bytes << " bytes in 2 s; " << poses << " poses meanwhile\n";
  EXPECT_GT(bytes, 100'000u);
  EXPECT_GE(poses, 100) << "at 200 Hz, 400 expected in 2 s";
  const json st = status(rig_.socket());
  EXPECT_GT(sensor(st, "gnss0", "errors"), errors_before + 10) << st.dump();
  // The IMU path is not starved by the flood: its queue drops at most 2 % of the samples.
  // Not 0: with the flood's parser, the rig's writer and a parallel test on 2 cores, the
  // fusion thread can be descheduled for tens of ms (7 of 825 dropped, seen once while a
  // compiler ran beside ctest -j2); every drop is counted.
  EXPECT_LE(sensor(st, "imu0", "dropped"), sensor(st, "imu0", "samples") / 50) << st.dump();
  EXPECT_TRUE(watcher_->wait(Watcher::fixes_after(end, 2), 5000)) << server_->err();
  expect_clean();
}

// A receiver that resets: its UTC jumps back an hour and its date is 1024 weeks early
// (the GPS week-rollover bug). Fixes keep coming on the host clock, the date is moved
// forward (the fix's UTC is in 2026, not 2006), the filter keeps publishing.
TEST_F(FaultProcess, ReceiverResetAndWeekRolloverKeepFixesAndPoses) {
  start();
  std::int64_t utc_before = 0;
  for (const auto& s : watcher_->seen())
    if (s.fix && s.utc_unix_ns) utc_before = s.utc_unix_ns;
  ASSERT_GT(utc_before, 0);
  // hhmmss.ss: 10:00 -> 09:00; ddmmyy: 210626 -> 051106 (7168 days earlier).
  rig_.set_nmea_rewrite([](const std::string& line) {
    std::string body = line.substr(1, line.find('*') - 1);
    body = std::regex_replace(body, std::regex(",10(\\d\\d\\d\\d\\.\\d\\d),"), ",09$1,");
    body = std::regex_replace(body, std::regex(",210626,"), ",051106,");
    return with_checksum(body);
  });
  const std::int64_t reset = monotonic_now_ns();
  ASSERT_TRUE(watcher_->wait(Watcher::fixes_after(reset + 500'000'000, 3), 10000))
      << server_->err();
  std::int64_t utc_after = 0;
  for (const auto& s : watcher_->seen())
    if (s.fix && s.t_ns > reset + 500'000'000 && s.utc_unix_ns) utc_after = s.utc_unix_ns;
  ASSERT_GT(utc_after, 0) << "fixes after the reset carry no UTC";
  // An hour back, same day: not 1024 weeks back.
  EXPECT_NEAR(static_cast<double>(utc_before - utc_after) * 1e-9, 3600.0, 120.0);
  EXPECT_TRUE(watcher_->wait(Watcher::poses_after(monotonic_now_ns(), 50), 5000));
  expect_clean();
}

// Bad IMU records (a duplicate stamp, a stamp 1 s back, 0.5 s or 30 s ahead): dropped and
// counted in imu0's errors, the filter keeps publishing in order. Then the IIO device
// is removed (sysfs directory and FIFO) for 3.5 s and re-added: poses resume within 2 s.
// (NaN cannot come from an IIO device: its channels are integers, and the driver takes
// only finite scales from sysfs.)
TEST_F(FaultProcess, BadImuRecordsAreCountedAndARemovedIioDeviceComesBack) {
  start();
  const std::uint64_t errors_before = sensor(status(rig_.socket()), "imu0", "errors");
  const std::int64_t injecting = monotonic_now_ns();
  for (int i = 0; i < 10; ++i) {
    rig_.inject_imu(ImuFault::kDuplicate);
    rig_.inject_imu(ImuFault::kBackward);
    rig_.inject_imu(ImuFault::kFarAhead);
    rig_.inject_imu(ImuFault::kAhead);
    const std::uint64_t n = rig_.imu_records_written();
    while (rig_.imu_records_written() < n + 10)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));  // the player's next records
  }
  EXPECT_TRUE(watcher_->wait(Watcher::poses_after(monotonic_now_ns(), 50), 5000));
  json st;
  for (int i = 0; i < 50; ++i) {  // the status is refreshed every 0.3 s
    st = status(rig_.socket());
    if (sensor(st, "imu0", "errors") >= errors_before + 40) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_EQ(sensor(st, "imu0", "errors"), errors_before + 40) << st.dump();
  // No good sample was lost to a bad one: the poses step by the IMU period. (A record
  // 0.5 s ahead used to be taken, and the 100 good ones after it dropped as "not after
  // the previous one": a 0.5 s hole.)
  std::int64_t prev = 0, max_step = 0;
  for (const auto& s : watcher_->seen()) {
    if (s.fix || !s.initialised || s.t_ns < injecting) continue;
    if (prev) max_step = std::max(max_step, s.t_ns - prev);
    prev = s.t_ns;
  }
  EXPECT_LT(max_step, 50'000'000) << "a hole in the poses: " << max_step * 1e-6 << " ms";

  rig_.unplug_imu();
  const std::int64_t gone = monotonic_now_ns();
  ASSERT_TRUE(wait_for_log(*server_, "imu0: cannot open", 5000)) << server_->err();
  while (monotonic_now_ns() < gone + 3'500'000'000)  // the outage being injected, as for GNSS
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  rig_.replug_imu();
  const std::int64_t back = monotonic_now_ns();
  ASSERT_TRUE(watcher_->wait(Watcher::poses_after(back, 1), 10000)) << server_->err();
  std::int64_t first = 0;
  for (const auto& s : watcher_->seen())
    if (!s.fix && s.initialised && s.t_ns > back && !first) first = s.rx_ns;
  const double recovery_s = static_cast<double>(first - back) * 1e-9;
  std::cerr << "iio re-added: first pose " << recovery_s << " s after\n";
  EXPECT_LT(recovery_s, 2.0) << server_->err();
  EXPECT_TRUE(watcher_->wait(Watcher::poses_after(back, 100), 5000));
  expect_clean();
}

// Hostile clients beside the watcher: 1,000 connect/disconnect cycles, 10^6 frames the
// server must skip (valid framing, unknown fields), 1,000 unparseable frames (each closes
// its connection), a frame announcing 4 GB, and a client that never reads. The watcher
// gets every message in order; the one that never reads is told what it lost.
TEST_F(FaultProcess, HostileClientsDoNotDisturbAWellBehavedOne) {
  // A short client queue, so that the client that never reads overflows it in seconds.
  std::string config = rig_.config("info");
  config.replace(config.find("service:\n"), 9, "service:\n  client_queue: 16\n");
  write_file(rig_.dir() / "geoposed.yaml", config);
  start();
  std::int64_t t_phase = monotonic_now_ns();
  const auto phase = [&](const char* what) {
    std::cerr << what << ": " << (monotonic_now_ns() - t_phase) * 1e-9 << " s\n";
    t_phase = monotonic_now_ns();
  };
  // A client that subscribes and never reads.
  Client sleeper = Client::connect(rig_.socket());
  sleeper.subscribe({v1::STREAM_POSE});
  const std::int64_t sleeping = monotonic_now_ns();

  for (int i = 0; i < 1000; ++i) {
    const int fd = connect_unix(rig_.socket());
    ASSERT_GE(fd, 0) << "cycle " << i << ": " << std::strerror(errno);
    ::close(fd);
  }
  phase("1000 connect/disconnect");

  {  // 10^6 frames of unknown fields (field 99, varint): skipped as the protocol says.
    Client flood = Client::connect(rig_.socket());
    std::string frames;
    const std::string frame("\x03\x00\x00\x00\x98\x06\x01", 7);
    for (int i = 0; i < 100'000; ++i) frames += frame;
    for (int k = 0; k < 10; ++k) {
      std::size_t off = 0;
      while (off < frames.size()) {
        const ssize_t w = ::send(flood.fd(), frames.data() + off, frames.size() - off, MSG_NOSIGNAL);
        ASSERT_GT(w, 0) << std::strerror(errno) << server_->err();
        off += static_cast<std::size_t>(w);
      }
    }
    flood.request_status();  // answered after all of them
    bool answered = false;
    for (int i = 0; i < 200 && !answered; ++i) {
      const auto env = flood.next(100);
      answered = env && env->has_status();
    }
    EXPECT_TRUE(answered) << "no status after 10^6 frames: " << server_->err();
  }
  phase("10^6 frames");

  for (int i = 0; i < 1000; ++i) {  // unparseable: each connection is closed
    const int fd = connect_unix(rig_.socket());
    ASSERT_GE(fd, 0);
    const std::string bad("\x04\x00\x00\x00\xff\xff\xff\xff", 8);
    ::send(fd, bad.data(), bad.size(), MSG_NOSIGNAL);
    if (i % 100 == 0) {
      EXPECT_TRUE(reads_to_eof(fd, 5000)) << "unparseable frame " << i;
    }
    ::close(fd);
  }
  phase("1000 unparseable");
  {
    const int fd = connect_unix(rig_.socket());
    ASSERT_GE(fd, 0);
    const std::string huge("\xff\xff\xff\xff", 4);
    ::send(fd, huge.data(), huge.size(), MSG_NOSIGNAL);
    EXPECT_TRUE(reads_to_eof(fd, 5000)) << "a 4 GB frame was not refused";
    ::close(fd);
  }
  EXPECT_TRUE(wait_for_log(*server_, "4294967295", 1000) ||
              wait_for_log(*server_, "too large", 1000))
      << server_->err();

  // 1,000 poses (5 s) after the sleeper's subscription: more than its socket buffer
  // (about 200 kB, some 500 poses) and its queue (16) hold.
  EXPECT_TRUE(watcher_->wait(Watcher::poses_after(sleeping, 1000), 15000));
  // What the sleeper reads now has a DropNotice where its queue overflowed.
  bool told = false;
  int read = 0;
  for (int i = 0; i < 5000 && !told; ++i, ++read) {
    const auto env = sleeper.next(2000);
    if (!env) break;
    told = env->has_drop_notice();
  }
  EXPECT_TRUE(told) << "the client that never read was not told of its drops; read " << read
                    << (sleeper.closed() ? ", closed" : "") << "\n" << server_->err();
  phase("sleeper");
  const json st = status(rig_.socket());
  EXPECT_EQ(st.value("publish_dropped", 0), 0) << st.dump();
  expect_clean();
}

// A host clock step: CLOCK_REALTIME jumps an hour ahead, then a day back, in the daemon's
// process (libfaketime, LD_PRELOAD: changing the host's clock needs root). Everything
// that matters runs on CLOCK_MONOTONIC: poses keep coming in order, stamped on the
// monotonic clock, no IMU record is taken for bad, fixes keep coming. The step is seen
// to take effect in the daemon's log timestamps (wall clock).
TEST_F(FaultProcess, AHostClockStepChangesNothingOnTheMonotonicClock) {
  const char* lib = "/usr/lib/x86_64-linux-gnu/faketime/libfaketimeMT.so.1";
  ASSERT_TRUE(fs::exists(lib)) << lib << " missing: scripts/setup installs libfaketime";
  const fs::path offset = rig_.dir() / "faketime";
  write_file(offset, "+0\n");
  server_.emplace(std::vector<std::string>{GEOPOSED_BINARY, "run", "--config",
                                           (rig_.dir() / "geoposed.yaml").string()},
                  std::vector<std::string>{std::string("LD_PRELOAD=") + lib,
                                           "FAKETIME_TIMESTAMP_FILE=" + offset.string(),
                                           "FAKETIME_NO_CACHE=1", "DONT_FAKE_MONOTONIC=1"});
  ASSERT_TRUE(testing::wait_for_listening(rig_.socket(), 15000)) << server_->err();
  rig_.start();
  watcher_.emplace(rig_.socket());
  ASSERT_TRUE(watcher_->wait(Watcher::poses_after(0, 20), 15000)) << server_->err();
  const std::uint64_t errors_before = sensor(status(rig_.socket()), "imu0", "errors");
  for (const auto& [step, seconds] : {std::pair{"+3600", 3600}, std::pair{"-86400", -86400}}) {
    write_file(offset, std::string(step) + "\n");
    const std::size_t from = server_->err().size();
    ASSERT_EQ(::kill(server_->pid(), SIGUSR1), 0);  // a log line stamped after the step
    ASSERT_TRUE(wait_for_log(*server_, "SIGUSR1: ignored", 5000, from)) << server_->err();
    const std::string& err = server_->err();
    const std::size_t at = err.find("SIGUSR1: ignored", from);
    const std::size_t begin = err.rfind('\n', at) == std::string::npos ? 0 : err.rfind('\n', at) + 1;
    const std::string line = err.substr(begin, at - begin);
    bool stepped = false;
    for (int minute = -1; minute <= 1 && !stepped; ++minute) {
      const std::time_t t = std::time(nullptr) + seconds + 60 * minute;
      char when[32];
      std::strftime(when, sizeof when, "[%Y-%m-%d %H:%M", std::localtime(&t));
      stepped = line.find(when) != std::string::npos;
    }
    EXPECT_TRUE(stepped) << "the step " << step << " did not reach the daemon: " << line;
    const std::int64_t now = monotonic_now_ns();
    ASSERT_TRUE(watcher_->wait(Watcher::poses_after(now, 200), 5000)) << server_->err();
    ASSERT_TRUE(watcher_->wait(Watcher::fixes_after(now, 2), 5000)) << server_->err();
    const auto seen = watcher_->seen();
    EXPECT_LT(std::llabs(seen.back().t_ns - monotonic_now_ns()), 3'000'000'000LL)
        << "poses are not on the monotonic clock";
  }
  EXPECT_EQ(sensor(status(rig_.socket()), "imu0", "errors"), errors_before);
  expect_clean();
}

// A daemon killed with SIGKILL leaves its socket file; a new one on the same path
// serves (the stale file is replaced, not "address in use").
TEST_F(FaultProcess, AStaleSocketLeftByAKilledDaemonIsReplaced) {
  start();
  watcher_.reset();
  EXPECT_EQ(server_->stop(SIGKILL), 128 + SIGKILL);
  ASSERT_TRUE(fs::exists(rig_.socket())) << "no stale socket to test with";
  server_.emplace(std::vector<std::string>{GEOPOSED_BINARY, "run", "--config",
                                           (rig_.dir() / "geoposed.yaml").string()});
  std::optional<Client> c;
  for (int i = 0; i < 750 && !c; ++i) {  // up to ~15 s on a loaded machine
    try {
      c.emplace(Client::connect(rig_.socket(), 1000));
    } catch (const ClientError&) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    ASSERT_EQ(server_->wait_exit(0), -1) << server_->err();
  }
  ASSERT_TRUE(c) << server_->err();
  c.reset();
  watcher_.emplace(rig_.socket());
  EXPECT_TRUE(watcher_->wait(Watcher::poses_after(monotonic_now_ns(), 20), 15000))
      << server_->err();
  expect_clean();
}

}  // namespace
}  // namespace geoposed
