#pragma once
// LiveRig: fake devices for `geoposed run`, driven by a simulated session: gnss0 is a
// pty the rig writes the session's NMEA into, imu0 and mag0 are fake IIO devices (a
// sysfs tree in a TempDir, FIFOs as the character devices) it writes the session's IMU
// and magnetometer records into, in real time, stamped on CLOCK_MONOTONIC. Used by
// run_process_tests and run_latency_bench. Header-only.

#include <fcntl.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "fake_iio.hpp"
#include "geoposed/core/session.hpp"
#include "run.hpp"
#include "temp_dir.hpp"

namespace geoposed::testing {

namespace fs = std::filesystem;

struct Event {
  std::int64_t t = 0;
  int kind = 0;  // 0 imu, 1 mag, 2 nmea
  double v[6] = {};
  std::string line;
};

/// The session's imu0, mag0 and gnss0 rows, merged by time.
inline std::vector<Event> read_events(const fs::path& s) {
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

inline std::string num(double x) {
  std::ostringstream o;
  o.precision(17);
  o << x;
  return o.str();
}

class LiveRig {
 public:
  /// Simulates the session and lays out the devices; false with `error` on failure.
  bool prepare(int duration_s, std::string& error) {
    const auto r =
        run({GEOPOSED_BINARY, "simulate", "--out", (dir_ / "s").string(), "--scenario", "smoke",
             "--seed", "2", "--duration", std::to_string(duration_s), "--no-camera"});
    if (r.exit_code != 0) {
      error = r.err;
      return false;
    }
    make_fake_iio(dir_ / "sys/iio:device0", dir_ / "dev/iio:device0", "bmi160", imu_channels(),
                  imu_scales());
    make_fake_iio(dir_ / "sys/iio:device1", dir_ / "dev/iio:device1", "ak8975", mag_channels(),
                  {{"magn", "0.0015"}}, true, "50");
    char name[256] = {};
    if (::openpty(&master_, &slave_, name, nullptr, nullptr) != 0) {
      error = "openpty failed";
      return false;
    }
    termios raw{};
    ::tcgetattr(slave_, &raw);
    ::cfmakeraw(&raw);  // no echo back into the master, which nobody reads
    ::tcsetattr(slave_, TCSANOW, &raw);
    pty_ = name;
    return true;
  }
  ~LiveRig() {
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
      << "\n    accelerometer_random_walk: " << num(c.imu0->accelerometer_random_walk);
    // ... and its declared bias spread (the default sensor's, as session.yaml says it).
    if (c.imu0->gyroscope_bias_sigma)
      y << "\n    gyroscope_bias_sigma: " << num(*c.imu0->gyroscope_bias_sigma);
    if (c.imu0->accelerometer_bias_sigma)
      y << "\n    accelerometer_bias_sigma: " << num(*c.imu0->accelerometer_bias_sigma);
    y << "\n  gnss0: {p_imu_antenna: [" << num(c.gnss0->p_imu_antenna.x()) << ", "
      << num(c.gnss0->p_imu_antenna.y()) << ", " << num(c.gnss0->p_imu_antenna.z()) << "]}\n";
    // The session's magnetometer as its calibration says (the simulator's default sensor
    // declares its residual hard iron: a calibrated sensor, whose heading is used at once).
    if (c.mag0 && (c.mag0->declination_deg || c.mag0->hard_iron_sigma_uT)) {
      y << "  mag0: {";
      if (c.mag0->declination_deg) y << "declination_deg: " << num(*c.mag0->declination_deg);
      if (c.mag0->declination_deg && c.mag0->hard_iron_sigma_uT) y << ", ";
      if (c.mag0->hard_iron_sigma_uT)
        y << "hard_iron_sigma_uT: " << num(*c.mag0->hard_iron_sigma_uT);
      y << "}\n";
    }
    y << "origin: {latitude_deg: " << num(o.latitude_deg)
      << ", longitude_deg: " << num(o.longitude_deg) << ", height_m: " << num(o.height_m) << "}\n"
      << "fusion: {magnetometer: {max_rate_hz: 2}}\n";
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

  /// Plays the session into the devices in real time until `stop_`. IMU and
  /// magnetometer records are stamped with their due time, or with the moment they are
  /// written (`stamp_at_write`, for latency measurements).
  void play(bool stamp_at_write = false) {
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
      const std::int64_t stamp = stamp_at_write ? monotonic_now_ns() : due;
      if (e.kind == 0) {
        const double w[3] = {e.v[0], e.v[1], e.v[2]}, a[3] = {e.v[3], e.v[4], e.v[5]};
        const auto r = imu_record(a, w, stamp);
        if (!write_all(imu, r.data(), r.size())) break;
      } else if (e.kind == 1) {
        const double m[3] = {e.v[0], e.v[1], e.v[2]};
        const auto r = mag_record(m, stamp);
        if (!write_all(mag, r.data(), r.size())) break;
      } else {
        write_all(master_, reinterpret_cast<const std::uint8_t*>(e.line.data()), e.line.size());
      }
    }
    ::close(imu);
    ::close(mag);
  }

  const TempDir& dir() const { return dir_; }
  fs::path session() const { return dir_ / "s"; }
  void stop() { stop_ = true; }

 private:
  TempDir dir_;
  int master_ = -1, slave_ = -1;
  std::string pty_;
  std::atomic<bool> stop_{false};
};

}  // namespace geoposed::testing
