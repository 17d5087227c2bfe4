#pragma once
// FaultRig: LiveRig's simulated session and configuration for `geoposed run`, with devices
// a test can break while the daemon runs (issue 16):
//  - gnss0 is a pseudo-terminal reached through a symlink, as udev makes one: unplug()
//    closes the pty and removes the link, replug() opens a new pty and points the link at
//    it; flood garbage into it (garbage()), or rewrite the sentences (set_nmea_rewrite:
//    a receiver reset, a week-rollover date);
//  - imu0 is a fake IIO device: unplug_imu() closes the FIFO and removes the device's
//    sysfs directory and FIFO, replug_imu() lays them out again; inject_imu() adds bad
//    records (duplicate, backward, far-ahead stamps) before the next good one.
// The player writes the session in real time on a thread, stamped on CLOCK_MONOTONIC,
// and never blocks on a device (a full pty or a missing reader skips the write).
// Header-only; used by fault_process_test.cpp.

#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <functional>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "live_rig.hpp"

namespace geoposed::testing {

enum class ImuFault { kDuplicate, kBackward, kFarAhead, kAhead };

class FaultRig {
 public:
  bool prepare(int duration_s, std::string& error) {
    if (!rig_.prepare(duration_s, error)) return false;
    events_ = read_events(rig_.session());
    if (!open_pty(error)) return false;
    return true;
  }
  ~FaultRig() {
    stop();
    close_pty();
    if (imu_ >= 0) ::close(imu_);
    if (mag_ >= 0) ::close(mag_);
  }

  /// LiveRig's configuration with gnss0 on the symlink.
  std::string config(const std::string& level) const {
    std::string y = rig_.config(level);
    const std::string key = "gnss0: {device: ";
    const auto at = y.find(key) + key.size();
    y.replace(at, y.find(',', at) - at, link().string());
    return y;
  }
  std::string socket() const { return rig_.socket(); }
  const TempDir& dir() const { return rig_.dir(); }
  fs::path link() const { return rig_.dir() / "gnss0"; }

  // ---- GNSS ----
  void unplug() {
    std::lock_guard<std::mutex> lock(pty_mutex_);
    close_pty();
    fs::remove(link());
  }
  bool replug() {
    std::lock_guard<std::mutex> lock(pty_mutex_);
    std::string error;
    return open_pty(error);
  }
  /// Writes random bytes (CR/LF and '$' included) into the pty as fast as the daemon
  /// takes them, for `ns` of host time; returns the bytes written. Not while the pty is
  /// being replugged (it writes to the pty open when it starts, beside the player).
  std::uint64_t garbage(std::int64_t ns) {
    int fd = -1;
    {
      std::lock_guard<std::mutex> lock(pty_mutex_);
      fd = master_;
    }
    std::mt19937_64 rng(16);
    std::vector<char> chunk(4096);
    std::uint64_t written = 0;
    const std::int64_t end = monotonic_now_ns() + ns;
    while (monotonic_now_ns() < end) {
      for (char& c : chunk) c = static_cast<char>(rng());
      const ssize_t w = ::write(fd, chunk.data(), chunk.size());
      if (w > 0) {
        written += static_cast<std::uint64_t>(w);
      } else {
        pollfd p{fd, POLLOUT, 0};  // full: wait until the daemon has read some
        ::poll(&p, 1, 10);
      }
    }
    return written;
  }
  /// Applied to every NMEA line (without CR/LF) before it is written; empty: as recorded.
  void set_nmea_rewrite(std::function<std::string(const std::string&)> f) {
    std::lock_guard<std::mutex> lock(pty_mutex_);
    rewrite_ = std::move(f);
  }

  // ---- IMU ----
  void unplug_imu() {
    std::lock_guard<std::mutex> lock(imu_mutex_);
    imu_present_ = false;
    if (imu_ >= 0) ::close(imu_);
    imu_ = -1;
    fs::remove_all(rig_.dir() / "sys/iio:device0");
    fs::remove(rig_.dir() / "dev/iio:device0");
  }
  void replug_imu() {
    std::lock_guard<std::mutex> lock(imu_mutex_);
    make_fake_iio(rig_.dir() / "sys/iio:device0", rig_.dir() / "dev/iio:device0", "bmi160",
                  imu_channels(), imu_scales());
    imu_present_ = true;
  }
  void inject_imu(ImuFault f) {
    std::lock_guard<std::mutex> lock(imu_mutex_);
    faults_.push_back(f);
  }
  std::uint64_t imu_records_written() const { return imu_written_; }

  /// What reached a device (written whole), by kind (0 imu, 1 mag, 2 nmea): the stamp
  /// of each IMU/magnetometer record, the CLOCK_MONOTONIC write time of each NMEA line.
  std::vector<std::int64_t> fed(int kind) const {
    std::lock_guard<std::mutex> lock(fed_mutex_);
    return fed_[kind];
  }
  /// Waits up to timeout_ms for the player to reach the end of the session.
  bool wait_finished(int timeout_ms) {
    std::unique_lock<std::mutex> lock(fed_mutex_);
    return finished_cv_.wait_for(lock, std::chrono::milliseconds(timeout_ms),
                                 [&] { return finished_; });
  }

  /// Starts / stops the player thread.
  void start() {
    player_ = std::thread([this] { play(); });
  }
  void stop() {
    stop_ = true;
    if (player_.joinable()) player_.join();
  }

 private:
  bool open_pty(std::string& error) {
    char name[256] = {};
    if (::openpty(&master_, &slave_, name, nullptr, nullptr) != 0) {
      error = "openpty failed";
      return false;
    }
    termios raw{};
    ::tcgetattr(slave_, &raw);
    ::cfmakeraw(&raw);
    ::tcsetattr(slave_, TCSANOW, &raw);
    ::fcntl(master_, F_SETFL, ::fcntl(master_, F_GETFL) | O_NONBLOCK);
    // Not inherited by the daemon: closing the master here must hang its line up.
    ::fcntl(master_, F_SETFD, FD_CLOEXEC);
    ::fcntl(slave_, F_SETFD, FD_CLOEXEC);
    // udev's way: a new link, renamed over the old one.
    const fs::path tmp = link().string() + ".new";
    fs::remove(tmp);
    fs::create_symlink(name, tmp);
    fs::rename(tmp, link());
    return true;
  }
  void close_pty() {
    if (master_ >= 0) ::close(master_);
    if (slave_ >= 0) ::close(slave_);
    master_ = slave_ = -1;
  }
  /// Opens a FIFO for writing without waiting (-1: no reader yet, or no FIFO).
  static int try_open(const fs::path& fifo) {
    const int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd >= 0) ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
    return fd;
  }
  static bool write_or_close(int& fd, const std::vector<std::uint8_t>& r) {
    if (fd >= 0 && !write_all(fd, r.data(), r.size())) {  // EPIPE: the reader went away
      ::close(fd);
      fd = -1;
      return false;
    }
    return fd >= 0;
  }
  void log_fed(int kind, std::int64_t t) {
    std::lock_guard<std::mutex> lock(fed_mutex_);
    fed_[kind].push_back(t);
  }

  void play() {
    if (events_.empty()) return;
    const fs::path mag_fifo = rig_.dir() / "dev/iio:device1";
    const fs::path imu_fifo = rig_.dir() / "dev/iio:device0";
    const std::int64_t T0 = monotonic_now_ns() + 100'000'000, t0 = events_.front().t;
    for (const Event& e : events_) {
      if (stop_) break;
      const std::int64_t due = T0 + (e.t - t0);
      while (!stop_ && monotonic_now_ns() < due)
        std::this_thread::sleep_for(std::chrono::microseconds(std::max<std::int64_t>(
            50, std::min<std::int64_t>(2000, (due - monotonic_now_ns()) / 1000))));
      if (e.kind == 0) {
        std::lock_guard<std::mutex> lock(imu_mutex_);
        if (!imu_present_) continue;
        if (imu_ < 0) imu_ = try_open(imu_fifo);
        if (imu_ < 0) continue;
        const double w[3] = {e.v[0], e.v[1], e.v[2]}, a[3] = {e.v[3], e.v[4], e.v[5]};
        for (const ImuFault f : faults_) {
          const std::int64_t t = f == ImuFault::kDuplicate  ? last_imu_t_
                                 : f == ImuFault::kBackward ? last_imu_t_ - 1'000'000'000
                                 : f == ImuFault::kAhead    ? due + 500'000'000
                                                            : due + 30'000'000'000;
          write_or_close(imu_, imu_record(a, w, t));
        }
        faults_.clear();
        if (write_or_close(imu_, imu_record(a, w, due))) log_fed(0, due);
        last_imu_t_ = due;
        ++imu_written_;
      } else if (e.kind == 1) {
        if (mag_ < 0) mag_ = try_open(mag_fifo);
        const double m[3] = {e.v[0], e.v[1], e.v[2]};
        if (write_or_close(mag_, mag_record(m, due))) log_fed(1, due);
      } else {
        std::lock_guard<std::mutex> lock(pty_mutex_);
        if (master_ < 0) continue;
        std::string line = e.line;
        if (rewrite_) line = rewrite_(line.substr(0, line.size() - 2)) + "\r\n";
        const std::int64_t at = monotonic_now_ns();
        const ssize_t w = ::write(master_, line.data(), line.size());
        if (w == static_cast<ssize_t>(line.size())) log_fed(2, at);
      }
    }
    std::lock_guard<std::mutex> lock(fed_mutex_);
    finished_ = true;
    finished_cv_.notify_all();
  }

  LiveRig rig_;
  std::vector<Event> events_;
  std::mutex pty_mutex_, imu_mutex_;
  int master_ = -1, slave_ = -1;                                   // under pty_mutex_
  std::function<std::string(const std::string&)> rewrite_;         // under pty_mutex_
  int imu_ = -1;                                                   // under imu_mutex_
  bool imu_present_ = true;                                        // under imu_mutex_
  std::vector<ImuFault> faults_;                                   // under imu_mutex_
  std::int64_t last_imu_t_ = 0;                                    // under imu_mutex_
  int mag_ = -1;
  std::atomic<std::uint64_t> imu_written_{0};
  mutable std::mutex fed_mutex_;
  std::condition_variable finished_cv_;
  std::vector<std::int64_t> fed_[3];  // under fed_mutex_
  bool finished_ = false;             // under fed_mutex_
  std::atomic<bool> stop_{false};
  std::thread player_;
};

/// The NMEA checksum of the sentence between '$' and '*'.
inline std::string with_checksum(const std::string& body) {
  unsigned sum = 0;
  for (char c : body) sum ^= static_cast<unsigned char>(c);
  char hex[4];
  std::snprintf(hex, sizeof hex, "%02X", sum);
  return "$" + body + "*" + hex;
}

}  // namespace geoposed::testing
