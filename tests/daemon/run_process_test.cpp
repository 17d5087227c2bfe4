// `geoposed run --config FILE` as a real process on fake devices: gnss0 is a pty the
// test writes a simulated session's NMEA into, imu0 and mag0 are fake IIO devices (a
// sysfs tree in a TempDir, FIFOs as the character devices) the test writes that
// session's IMU and magnetometer records into, in real time, stamped on
// CLOCK_MONOTONIC. geoposectl receives GNSS fixes and fused poses; SIGHUP changes the
// log level (seen in stderr); SIGTERM exits 0 and removes the socket.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <pty.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "child.hpp"
#include "fake_iio.hpp"
#include "geoposed/core/session.hpp"
#include "run.hpp"
#include "temp_dir.hpp"

namespace geoposed {
namespace {

using nlohmann::json;
using namespace geoposed::testing;
namespace fs = std::filesystem;

struct Event {
  std::int64_t t = 0;
  int kind = 0;  // 0 imu, 1 mag, 2 nmea
  double v[6] = {};
  std::string line;
};

/// The session's imu0, mag0 and gnss0 rows, merged by time.
std::vector<Event> read_events(const fs::path& s) {
  std::vector<Event> ev;
  const auto csv = [&](const fs::path& f, int kind, int n) {
    std::ifstream in(f);
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::replace(line.begin(), line.end(), ',', ' ');
      std::istringstream ls(line);
      Event e;
      e.kind = kind;
      ls >> e.t;
      for (int i = 0; i < n; ++i) ls >> e.v[i];
      ev.push_back(e);
    }
  };
  csv(s / "imu0/data.csv", 0, 6);
  csv(s / "mag0/data.csv", 1, 3);
  std::ifstream in(s / "gnss0/nmea.txt");
  std::string line;
  while (std::getline(in, line)) {
    const auto sp = line.find(' ');
    if (sp == std::string::npos) continue;
    Event e;
    e.kind = 2;
    e.t = std::stoll(line.substr(0, sp));
    e.line = line.substr(sp + 1) + "\r\n";
    ev.push_back(e);
  }
  std::stable_sort(ev.begin(), ev.end(), [](const Event& a, const Event& b) { return a.t < b.t; });
  return ev;
}

std::string num(double x) {
  std::ostringstream o;
  o.precision(17);
  o << x;
  return o.str();
}

class RunProcess : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto r = run({GEOPOSED_BINARY, "simulate", "--out", (dir_ / "s").string(), "--scenario",
                        "smoke", "--seed", "2", "--duration", "8", "--no-camera"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    make_fake_iio(dir_ / "sys/iio:device0", dir_ / "dev/iio:device0", "bmi160", imu_channels(),
                  imu_scales());
    make_fake_iio(dir_ / "sys/iio:device1", dir_ / "dev/iio:device1", "ak8975", mag_channels(),
                  {{"magn", "0.0015"}}, true, "50");
    char name[256] = {};
    ASSERT_EQ(::openpty(&master_, &slave_, name, nullptr, nullptr), 0);
    termios raw{};
    ::tcgetattr(slave_, &raw);
    ::cfmakeraw(&raw);  // no echo back into the master, which nobody reads
    ::tcsetattr(slave_, TCSANOW, &raw);
    pty_ = name;
  }
  void TearDown() override {
    if (master_ >= 0) ::close(master_);
    if (slave_ >= 0) ::close(slave_);
  }

  std::string config(const std::string& level) const {
    const SessionLayout layout = open_session(dir_ / "s");
    const SessionCalibration& c = layout.metadata.calibration;
    const Geodetic& o = *layout.metadata.origin;
    std::ostringstream y;
    y << "logging: {level: " << level << "}\n"
      << "service:\n  socket: " << socket() << "\n  status_period_s: 0.3\n"
      << "devices:\n  gnss0: {device: " << pty_ << ", baud: 115200}\n"
      << "  imu0: {sysfs: " << (dir_ / "sys/iio:device0").string()
      << ", dev: " << (dir_ / "dev/iio:device0").string() << ", sampling_frequency: 200}\n"
      << "  mag0: {sysfs: " << (dir_ / "sys/iio:device1").string()
      << ", dev: " << (dir_ / "dev/iio:device1").string() << "}\n"
      << "calibration:\n  imu0:\n    update_rate: " << num(c.imu0->update_rate_hz)
      << "\n    gyroscope_noise_density: " << num(c.imu0->gyroscope_noise_density)
      << "\n    gyroscope_random_walk: " << num(c.imu0->gyroscope_random_walk)
      << "\n    accelerometer_noise_density: " << num(c.imu0->accelerometer_noise_density)
      << "\n    accelerometer_random_walk: " << num(c.imu0->accelerometer_random_walk)
      << "\n  gnss0: {p_imu_antenna: [" << num(c.gnss0->p_imu_antenna.x()) << ", "
      << num(c.gnss0->p_imu_antenna.y()) << ", " << num(c.gnss0->p_imu_antenna.z()) << "]}\n";
    if (c.mag0 && c.mag0->declination_deg)
      y << "  mag0: {declination_deg: " << num(*c.mag0->declination_deg) << "}\n";
    y << "origin: {latitude_deg: " << num(o.latitude_deg)
      << ", longitude_deg: " << num(o.longitude_deg) << ", height_m: " << num(o.height_m) << "}\n"
      << "fusion: {reserved: yes}\n";
    return y.str();
  }
  std::string socket() const { return (dir_ / "g.sock").string(); }

  /// Opens a FIFO for writing once the daemon has opened it for reading (up to 10 s).
  int open_writer(const fs::path& fifo) {
    for (int i = 0; i < 500 && !stop_; ++i) {
      const int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK | O_CLOEXEC);
      if (fd >= 0) {
        ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
        return fd;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));  // ENXIO: no reader yet
    }
    return -1;
  }

  /// Plays the session into the devices in real time until `stop_`.
  void play() {
    const auto events = read_events(dir_ / "s");
    const int imu = open_writer(dir_ / "dev/iio:device0");
    const int mag = open_writer(dir_ / "dev/iio:device1");
    if (imu < 0 || mag < 0 || events.empty()) {
      if (imu >= 0) ::close(imu);
      if (mag >= 0) ::close(mag);
      return;
    }
    const std::int64_t T0 = monotonic_now_ns() + 100'000'000, t0 = events.front().t;
    for (const Event& e : events) {
      if (stop_) break;
      const std::int64_t due = T0 + (e.t - t0);
      while (!stop_ && monotonic_now_ns() < due)
        std::this_thread::sleep_for(std::chrono::microseconds(std::max<std::int64_t>(
            50, std::min<std::int64_t>(2000, (due - monotonic_now_ns()) / 1000))));
      if (e.kind == 0) {
        const double w[3] = {e.v[0], e.v[1], e.v[2]}, a[3] = {e.v[3], e.v[4], e.v[5]};
        const auto r = imu_record(a, w, due);
        if (!write_all(imu, r.data(), r.size())) break;
      } else if (e.kind == 1) {
        const double m[3] = {e.v[0], e.v[1], e.v[2]};
        const auto r = mag_record(m, due);
        if (!write_all(mag, r.data(), r.size())) break;
      } else {
        write_all(master_, reinterpret_cast<const std::uint8_t*>(e.line.data()), e.line.size());
      }
    }
    ::close(imu);
    ::close(mag);
  }

  TempDir dir_;
  int master_ = -1, slave_ = -1;
  std::string pty_;
  std::atomic<bool> stop_{false};
};

/// Collects sd_notify datagrams on its own thread, as the service manager would.
class NotifyListener {
 public:
  explicit NotifyListener(const fs::path& path) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strncpy(a.sun_path, path.c_str(), sizeof a.sun_path - 1);
    ok_ = fd_ >= 0 && ::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    timeval tv{0, 50000};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    thread_ = std::thread([this] {
      char buf[4096];
      while (!stop_) {
        const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
        if (n <= 0) continue;
        std::lock_guard lock(mu_);
        messages_.emplace_back(buf, static_cast<std::size_t>(n));
      }
    });
  }
  ~NotifyListener() {
    stop_ = true;
    thread_.join();
    ::close(fd_);
  }
  bool ok() const { return ok_; }
  /// Index of the first message at or after `from` that starts with `prefix`, or -1.
  int find(const std::string& prefix, int from = 0) {
    std::lock_guard lock(mu_);
    for (std::size_t i = static_cast<std::size_t>(from); i < messages_.size(); ++i)
      if (messages_[i].rfind(prefix, 0) == 0) return static_cast<int>(i);
    return -1;
  }
  std::string all() {
    std::lock_guard lock(mu_);
    std::string s;
    for (const auto& m : messages_) s += m + "\n";
    return s;
  }

 private:
  int fd_ = -1;
  bool ok_ = false;
  std::atomic<bool> stop_{false};
  std::mutex mu_;
  std::vector<std::string> messages_;
  std::thread thread_;
};

bool wait_for_file(const fs::path& p, int timeout_ms) {
  for (int i = 0; i < timeout_ms / 20; ++i) {
    if (fs::exists(p)) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return fs::exists(p);
}

TEST_F(RunProcess, LiveDevicesToClientsReloadAndCleanStop) {
  write_file(dir_ / "geoposed.yaml", config("info"));
  NotifyListener notify(dir_ / "notify.sock");
  ASSERT_TRUE(notify.ok());
  Child server({GEOPOSED_BINARY, "run", "--config", (dir_ / "geoposed.yaml").string()},
               {"NOTIFY_SOCKET=" + (dir_ / "notify.sock").string()});
  ASSERT_TRUE(wait_for_file(socket(), 5000)) << server.err();
  std::thread player([this] { play(); });
  struct StopPlayer {
    std::thread& t;
    std::atomic<bool>& stop;
    ~StopPlayer() {
      stop = true;
      t.join();
    }
  } stop_player{player, stop_};

  Child client({GEOPOSECTL_BINARY, "--socket", socket(), "watch", "--json", "--gnss"});
  int fixes = 0, poses = 0, imu_rate_steps = 0;
  std::int64_t last_pose_t = 0;
  const SessionLayout layout = open_session(dir_ / "s");
  const Geodetic origin = *layout.metadata.origin;
  while (fixes < 3 || poses < 50) {
    const auto line = client.read_line(10000);
    ASSERT_TRUE(line) << "no more output from geoposectl; fixes " << fixes << ", poses " << poses
                      << "\nserver stderr:\n"
                      << server.err();
    const json j = json::parse(*line);
    // Everything is near the origin (the smoke walk is within 40 m of it).
    EXPECT_NEAR(j["latitude_deg"].get<double>(), origin.latitude_deg, 1e-3) << *line;
    EXPECT_NEAR(j["longitude_deg"].get<double>(), origin.longitude_deg, 1e-3) << *line;
    if (j["source"] == "gnss") {
      ++fixes;
    } else if (j["source"] == "filter") {
      EXPECT_EQ(j["frame"], "body");
      EXPECT_TRUE(j["initialised"].get<bool>());
      EXPECT_GT(j["t_ns"].get<std::int64_t>(), last_pose_t);  // in order
      // At the IMU rate: one pose per 5 ms IMU sample (the samples' own stamps).
      if (last_pose_t &&
          std::llabs(j["t_ns"].get<std::int64_t>() - last_pose_t - 5'000'000) < 500'000)
        ++imu_rate_steps;
      last_pose_t = j["t_ns"].get<std::int64_t>();
      // Stamped on this host's monotonic clock, as the samples were: recent.
      EXPECT_LT(std::llabs(monotonic_now_ns() - last_pose_t), 3'000'000'000LL);
      ++poses;
    }
  }

  EXPECT_GE(imu_rate_steps, 40) << "body poses are not at the IMU rate";

  // The service manager was told: ready, a status line naming the sensors, watchdog
  // beats (from the fusion thread's progress).
  EXPECT_GE(notify.find("READY=1"), 0) << notify.all();
  EXPECT_GE(notify.find("WATCHDOG=1"), 0) << notify.all();
  EXPECT_GE(notify.find("STATUS=tracking"), 0) << notify.all();
  EXPECT_NE(notify.all().find("imu0 "), std::string::npos) << notify.all();
  // ... and so is a client asking for the status: per-sensor rates.
  const auto status = run({GEOPOSECTL_BINARY, "--socket", socket(), "status", "--json"});
  ASSERT_EQ(status.exit_code, 0) << status.err;
  const json st = json::parse(status.out);
  EXPECT_TRUE(st["filter_initialised"].get<bool>()) << status.out;
  for (const char* sensor : {"gnss0", "imu0", "mag0"}) {
    ASSERT_TRUE(st["sensors"].contains(sensor)) << status.out;
    EXPECT_GT(st["sensors"][sensor]["rate_hz"].get<double>(), 0) << status.out;
  }
  EXPECT_NEAR(st["sensors"]["imu0"]["rate_hz"].get<double>(), 200, 60) << status.out;

  // SIGHUP: logging.level info -> debug is applied (and logged), status lines at debug
  // level appear from then on.
  EXPECT_EQ(server.err().find("status:"), std::string::npos) << "debug output at level info";
  write_file(dir_ / "geoposed.yaml", config("debug"));
  ASSERT_EQ(::kill(server.pid(), SIGHUP), 0);
  bool reloaded = false, debug_seen = false;
  for (int i = 0; i < 100 && !(reloaded && debug_seen); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    const std::string& err = server.err();
    const auto at = err.find("reload: applied: logging.level info -> debug");
    reloaded = at != std::string::npos;
    debug_seen = reloaded && err.find("status:", at) != std::string::npos;
  }
  EXPECT_TRUE(reloaded) << server.err();
  EXPECT_TRUE(debug_seen) << server.err();
  const int reloading = notify.find("RELOADING=1");
  EXPECT_GE(reloading, 0) << notify.all();
  EXPECT_GT(notify.find("READY=1", reloading), reloading) << notify.all();

  // SIGTERM: exit 0, socket removed.
  client.stop(SIGTERM);
  EXPECT_EQ(server.stop(SIGTERM), 0) << server.err();
  EXPECT_FALSE(fs::exists(socket())) << "socket not removed";
  EXPECT_NE(server.err().find("SIGTERM: stopping"), std::string::npos) << server.err();
  EXPECT_GE(notify.find("STOPPING=1"), 0) << notify.all();
  EXPECT_NE(server.err().find("stopped:"), std::string::npos) << server.err();
  if (std::getenv("GEOPOSED_TEST_VERBOSE")) std::cerr << server.err();
}

TEST(RunCli, ConfigurationErrorsAreNamed) {
  TempDir dir_;
  write_file(dir_ / "geoposed.yaml", "devices:\n  cam0: /dev/video0\n");
  auto r = run({GEOPOSED_BINARY, "run", "--config", (dir_ / "geoposed.yaml").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("geoposed.yaml:2: devices.cam0: camera driver not implemented yet"),
            std::string::npos)
      << r.err;
  write_file(dir_ / "geoposed.yaml", "logging: {level: info}\n");
  r = run({GEOPOSED_BINARY, "run", "--config", (dir_ / "geoposed.yaml").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no devices"), std::string::npos) << r.err;
  r = run({GEOPOSED_BINARY, "run"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--config"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace geoposed
