#pragma once
// A fake IIO device for tests: a sysfs directory tree laid out as the kernel's
// (name, scan_elements/in_*_{en,type,index}, in_*_scale, buffer/{enable,length},
// sampling_frequency, current_timestamp_clock) and a FIFO standing in for
// /dev/iio:deviceN, plus a packer that writes records in the scan layout the kernel
// uses. Header-only; used by the driver tests and the `geoposed run` process test.

#include <fcntl.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace geoposed::testing {

struct FakeIioChannel {
  std::string name;  ///< "accel_x", "timestamp", ...
  int index = 0;
  std::string type;      ///< "le:s16/16>>0"
  bool enabled = false;  ///< initial _en value (the driver sets its own)
};

inline void write_attr_file(const std::filesystem::path& p, const std::string& text) {
  std::filesystem::create_directories(p.parent_path());
  std::ofstream(p) << text << "\n";
}

inline std::string read_attr_file(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::string s;
  std::getline(in, s);
  return s;
}

/// Every file below `dir` with its modification time and (first line of) content: two
/// snapshots differ when anything was written (with age_files before the first).
inline std::map<std::string, std::pair<std::filesystem::file_time_type, std::string>> snapshot(
    const std::filesystem::path& dir) {
  std::map<std::string, std::pair<std::filesystem::file_time_type, std::string>> files;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    if (e.is_regular_file())
      files[e.path().string()] = {std::filesystem::last_write_time(e.path()),
                                  read_attr_file(e.path())};
  return files;
}

/// Sets every file's modification time below `dir` a day back, so that any write shows.
inline void age_files(const std::filesystem::path& dir) {
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    if (e.is_regular_file())
      std::filesystem::last_write_time(
          e.path(), std::filesystem::file_time_type::clock::now() - std::chrono::hours(24));
}

/// Lays out `sysfs` (the iio:deviceN directory) and makes `dev` a FIFO.
/// `scales` maps attribute stems ("accel", "anglvel_x") to in_<stem>_scale values.
inline void make_fake_iio(const std::filesystem::path& sysfs, const std::filesystem::path& dev,
                          const std::string& name, const std::vector<FakeIioChannel>& channels,
                          const std::map<std::string, std::string>& scales,
                          bool with_clock_attr = true, const std::string& frequency = "200") {
  write_attr_file(sysfs / "name", name);
  for (const FakeIioChannel& c : channels) {
    const auto el = sysfs / "scan_elements" / ("in_" + c.name);
    write_attr_file(el.string() + "_en", c.enabled ? "1" : "0");
    write_attr_file(el.string() + "_type", c.type);
    write_attr_file(el.string() + "_index", std::to_string(c.index));
  }
  for (const auto& [stem, value] : scales)
    write_attr_file(sysfs / ("in_" + stem + "_scale"), value);
  write_attr_file(sysfs / "buffer" / "enable", "0");
  write_attr_file(sysfs / "buffer" / "length", "128");
  write_attr_file(sysfs / "sampling_frequency", frequency);
  if (with_clock_attr) write_attr_file(sysfs / "current_timestamp_clock", "realtime");
  if (!dev.empty()) {
    std::filesystem::create_directories(dev.parent_path());
    ::mkfifo(dev.c_str(), 0600);
  }
}

/// Little-endian bytes of `v` in `n` bytes.
inline void put_le(std::vector<std::uint8_t>& out, std::size_t at, std::uint64_t v, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) out[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}

inline std::int64_t monotonic_now_ns() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

/// The usual test IMU record: accel x,y,z (index 0..2) and anglvel x,y,z (3..5) as
/// le:s16/16, timestamp (index 6) le:s64/64: 12 bytes, padded to 16, +8 = 24 bytes.
inline std::vector<FakeIioChannel> imu_channels() {
  return {{"accel_x", 0, "le:s16/16>>0"},   {"accel_y", 1, "le:s16/16>>0"},
          {"accel_z", 2, "le:s16/16>>0"},   {"anglvel_x", 3, "le:s16/16>>0"},
          {"anglvel_y", 4, "le:s16/16>>0"}, {"anglvel_z", 5, "le:s16/16>>0"},
          {"timestamp", 6, "le:s64/64>>0"}};
}
constexpr double kAccelScale = 0.0012;     // m/s^2 per LSB (+-39 m/s^2)
constexpr double kAnglvelScale = 0.00013;  // rad/s per LSB (+-4.3 rad/s)
inline std::map<std::string, std::string> imu_scales() {
  return {{"accel", "0.001200"}, {"anglvel", "0.000130"}};
}

inline std::int16_t lsb(double value, double scale) {
  const double r = value / scale;
  return static_cast<std::int16_t>(r < 0 ? r - 0.5 : r + 0.5);
}

/// One 24-byte record of imu_channels().
inline std::vector<std::uint8_t> imu_record(const double a[3], const double w[3],
                                            std::int64_t t_ns) {
  std::vector<std::uint8_t> r(24, 0);
  for (int i = 0; i < 3; ++i) {
    put_le(r, 2 * static_cast<std::size_t>(i), static_cast<std::uint16_t>(lsb(a[i], kAccelScale)),
           2);
    put_le(r, 6 + 2 * static_cast<std::size_t>(i),
           static_cast<std::uint16_t>(lsb(w[i], kAnglvelScale)), 2);
  }
  put_le(r, 16, static_cast<std::uint64_t>(t_ns), 8);
  return r;
}

/// Magnetometer: magn x,y,z le:s16/16 (index 0..2) + timestamp: 6 bytes, padded to 8,
/// +8 = 16 bytes; scale in Gauss per LSB.
inline std::vector<FakeIioChannel> mag_channels() {
  return {{"magn_x", 0, "le:s16/16>>0"},
          {"magn_y", 1, "le:s16/16>>0"},
          {"magn_z", 2, "le:s16/16>>0"},
          {"timestamp", 3, "le:s64/64>>0"}};
}
constexpr double kMagnScaleGauss = 0.0015;
inline std::vector<std::uint8_t> mag_record(const double m_uT[3], std::int64_t t_ns) {
  std::vector<std::uint8_t> r(16, 0);
  for (int i = 0; i < 3; ++i)
    put_le(r, 2 * static_cast<std::size_t>(i),
           static_cast<std::uint16_t>(lsb(m_uT[i] / 100.0, kMagnScaleGauss)), 2);
  put_le(r, 8, static_cast<std::uint64_t>(t_ns), 8);
  return r;
}

/// Writes all of `bytes` to `fd` (blocking); false on error.
inline bool write_all(int fd, const std::uint8_t* bytes, std::size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(fd, bytes, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    bytes += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

}  // namespace geoposed::testing
