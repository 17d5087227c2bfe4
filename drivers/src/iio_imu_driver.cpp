#include "geoposed/drivers/iio_imu_driver.hpp"

#include <fcntl.h>
#include <poll.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

namespace geoposed::drivers {
namespace fs = std::filesystem;
namespace {

constexpr DurationNs kMaxAge = 5 * kNanosecondsPerSecond;  // a record's time may lag now
// ... or lead it: a record is stamped before it is read, on the same clock (or moved
// onto it), so only clock-conversion noise can put it ahead. Small, because a record taken
// ahead makes every good one before its stamp "not after the previous one" (issue 16: one
// record 0.5 s ahead cost the next 100).
constexpr DurationNs kMaxAhead = 50'000'000;
constexpr double kGaussToMicrotesla = 100.0;

TimestampNs clock_ns(clockid_t id) {
  timespec ts{};
  ::clock_gettime(id, &ts);
  return static_cast<TimestampNs>(ts.tv_sec) * kNanosecondsPerSecond + ts.tv_nsec;
}

std::optional<std::string> read_attr(const fs::path& p) {
  std::ifstream in(p);
  if (!in) return std::nullopt;
  std::stringstream ss;
  ss << in.rdbuf();
  std::string s = ss.str();
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

bool write_attr(const fs::path& p, const std::string& value) {
  std::ofstream out(p);
  if (!out) return false;
  out << value << '\n';
  out.flush();
  return static_cast<bool>(out);
}

std::optional<double> read_number(const fs::path& p) {
  const auto s = read_attr(p);
  if (!s || s->empty()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(s->c_str(), &end);
  if (end == s->c_str() || *end != '\0' || !std::isfinite(v)) return std::nullopt;
  return v;
}

/// "accel_x" -> "accel"; "timestamp" -> "timestamp".
std::string channel_type(const std::string& name) {
  const auto us = name.rfind('_');
  if (us == std::string::npos) return name;
  const std::string axis = name.substr(us + 1);
  return axis == "x" || axis == "y" || axis == "z" ? name.substr(0, us) : name;
}

const std::vector<std::string> kWanted = {"accel_x",   "accel_y",   "accel_z", "anglvel_x",
                                          "anglvel_y", "anglvel_z", "magn_x",  "magn_y",
                                          "magn_z",    "timestamp"};

}  // namespace

std::optional<IioDevicePaths> find_iio_device(const std::string& device, const std::string& name,
                                              const fs::path& sysfs_root,
                                              const fs::path& dev_root) {
  if (!device.empty()) return IioDevicePaths{sysfs_root / device, dev_root / device};
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(sysfs_root, ec)) {
    const std::string dir = entry.path().filename().string();
    if (dir.rfind("iio:device", 0) != 0) continue;
    if (read_attr(entry.path() / "name") == name)
      return IioDevicePaths{entry.path(), dev_root / dir};
  }
  return std::nullopt;
}

std::optional<IioScanSetup> setup_iio_scan(const IioDriverConfig& config, bool enable,
                                           std::string& error) {
  const fs::path& sys = config.paths.sysfs;
  IioScanSetup s;
  const auto name = read_attr(sys / "name");
  if (!name) {
    error = (sys / "name").string() + ": cannot read (no such IIO device?)";
    return std::nullopt;
  }
  s.name = *name;
  fs::path scan_dir = sys / "scan_elements";
  fs::path buffer_dir = sys / "buffer";
  if (!fs::is_directory(scan_dir) && fs::is_directory(sys / "buffer0")) scan_dir = sys / "buffer0";
  if (!fs::is_directory(buffer_dir) && fs::is_directory(sys / "buffer0"))
    buffer_dir = sys / "buffer0";
  if (!fs::is_directory(scan_dir)) {
    error = sys.string() + ": no scan_elements: the device has no buffered interface";
    return std::nullopt;
  }
  if (!fs::exists(buffer_dir / "enable")) {
    error = (buffer_dir / "enable").string() + ": missing: the device has no buffer";
    return std::nullopt;
  }
  std::vector<std::string> elements;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(scan_dir, ec)) {
    const std::string f = entry.path().filename().string();
    if (f.size() > 6 && f.rfind("in_", 0) == 0 && f.compare(f.size() - 3, 3, "_en") == 0)
      elements.push_back(f.substr(3, f.size() - 6));
  }
  std::sort(elements.begin(), elements.end());
  const auto wanted = [](const std::string& el) {
    return std::find(kWanted.begin(), kWanted.end(), el) != kWanted.end();
  };
  // A buffer found enabled with every element we read that the device has (set up
  // beforehand: the udev rule, systemd/60-geoposed-iio.rules) is used as it is, without
  // a write to sysfs, and left enabled at close.
  bool prepared = read_attr(buffer_dir / "enable") == "1";
  for (const std::string& el : elements)
    if (prepared && wanted(el) && read_attr(scan_dir / ("in_" + el + "_en")) != "1")
      prepared = false;
  s.prepared = prepared;
  // Otherwise writes are best effort: under a sandbox (read-only /sys) or without
  // permission what is read back decides.
  if (!prepared) write_attr(buffer_dir / "enable", "0");
  const bool running = read_attr(buffer_dir / "enable") == "1";
  if (prepared)
    spdlog::info("{}: buffer prepared and enabled: using it as it is", config.label);
  else if (running)
    spdlog::warn("{}: buffer enabled without some of the elements the driver reads and not "
                 "writable: using it as it is",
                 config.label);
  // Every scan element: ours on, others off.
  for (const std::string& el : elements) {
    const bool want = wanted(el);
    if (!running) write_attr(scan_dir / ("in_" + el + "_en"), want ? "1" : "0");
    if (read_attr(scan_dir / ("in_" + el + "_en")) != "1") continue;
    IioChannel c;
    c.name = el;
    const std::string type = channel_type(el);
    auto type_text = read_attr(scan_dir / ("in_" + el + "_type"));
    if (!type_text) type_text = read_attr(scan_dir / ("in_" + type + "_type"));
    if (!type_text) {
      error = (scan_dir / ("in_" + el + "_type")).string() + ": missing";
      return std::nullopt;
    }
    std::string why;
    const auto t = parse_iio_scan_type(*type_text, &why);
    if (!t) {
      error = (scan_dir / ("in_" + el + "_type")).string() + ": " + why;
      return std::nullopt;
    }
    c.type = *t;
    const auto index = read_number(scan_dir / ("in_" + el + "_index"));
    if (!index || *index < 0 || *index != std::floor(*index)) {
      error = (scan_dir / ("in_" + el + "_index")).string() + ": missing or not an index";
      return std::nullopt;
    }
    c.index = static_cast<int>(*index);
    if (el != "timestamp") {
      // The per-channel attribute, else the shared one, else the default; one that exists
      // must hold a number (a driver's "nan" or garbage is an error naming the file, not
      // a silent scale of 1).
      const auto attribute = [&](const std::string& what, double fallback,
                                 bool positive) -> std::optional<double> {
        for (const fs::path& p : {sys / ("in_" + el + "_" + what), sys / ("in_" + type + "_" + what)}) {
          const auto text = read_attr(p);
          if (!text) continue;
          const auto v = read_number(p);
          if (!v || (positive && !(*v > 0.0))) {
            error = p.string() + ": '" + text->substr(0, 40) + "' is not " +
                    (positive ? "a number > 0" : "a finite number");
            return std::nullopt;
          }
          return v;
        }
        return fallback;
      };
      const auto scale = attribute("scale", 1.0, true);
      if (!scale) return std::nullopt;
      const auto offset = attribute("offset", 0.0, false);
      if (!offset) return std::nullopt;
      c.scale = *scale;
      c.offset = *offset;
    }
    s.channels.push_back(c);
  }
  s.scan_bytes = layout_scan(s.channels);
  const auto has = [&](const std::string& n) {
    return std::any_of(s.channels.begin(), s.channels.end(),
                       [&](const IioChannel& c) { return c.name == n; });
  };
  s.has_imu = has("accel_x") && has("accel_y") && has("accel_z") && has("anglvel_x") &&
              has("anglvel_y") && has("anglvel_z");
  s.has_mag = has("magn_x") && has("magn_y") && has("magn_z");
  s.has_timestamp = has("timestamp");
  if (!s.has_imu && !s.has_mag) {
    error = scan_dir.string() +
            ": neither in_accel_{x,y,z} + in_anglvel_{x,y,z} nor in_magn_{x,y,z} can be enabled";
    return std::nullopt;
  }
  if (fs::exists(sys / "current_timestamp_clock")) {
    if (!running) write_attr(sys / "current_timestamp_clock", "monotonic");
    s.timestamp_clock_monotonic = read_attr(sys / "current_timestamp_clock") == "monotonic";
  }
  if (config.sampling_frequency_hz > 0 && !running) {
    std::ostringstream f;
    f << config.sampling_frequency_hz;
    if (!write_attr(sys / "sampling_frequency", f.str()))
      spdlog::warn("{}: cannot set sampling_frequency to {}", config.label, f.str());
  }
  s.sampling_frequency_hz = read_number(sys / "sampling_frequency").value_or(0.0);
  if (config.buffer_length > 0 && !running &&
      !write_attr(buffer_dir / "length", std::to_string(config.buffer_length)))
    spdlog::warn("{}: cannot set buffer length", config.label);
  if (running) {
    // Set up by someone else: the configured values are not applied; say where they differ.
    if (config.sampling_frequency_hz > 0 &&
        std::abs(s.sampling_frequency_hz - config.sampling_frequency_hz) >
            1e-6 * config.sampling_frequency_hz)
      spdlog::warn("{}: sampling_frequency is {} Hz, not the configured {} Hz (the buffer was "
                   "set up before the driver: set the rate there, e.g. the udev rule's "
                   "GEOPOSED_IIO_SAMPLING_FREQUENCY)",
                   config.label, s.sampling_frequency_hz, config.sampling_frequency_hz);
    const auto length = read_number(buffer_dir / "length");
    if (config.buffer_length > 0 && length && *length != config.buffer_length)
      spdlog::warn("{}: buffer length is {}, not the configured {} (set up before the "
                   "driver: e.g. the udev rule's GEOPOSED_IIO_BUFFER_LENGTH)",
                   config.label, *length, config.buffer_length);
  }
  if (enable && !running) {
    write_attr(buffer_dir / "enable", "1");
    if (read_attr(buffer_dir / "enable") != "1") {
      error = (buffer_dir / "enable").string() +
              ": cannot enable the buffer (not writable: permissions, or a read-only /sys "
              "under geoposed.service, where the udev rule 60-geoposed-iio.rules must set "
              "it up; see docs/service.md, \"IIO under the unit\")";
      return std::nullopt;
    }
  }
  return s;
}

// ---- decoding ----

std::optional<TimestampNs> IioImuDriver::Decoder::record_time(const std::uint8_t* record,
                                                              TimestampNs rx_ns,
                                                              TimestampNs real_offset_ns) const {
  if (!setup_.has_timestamp) return rx_ns;
  const auto it = std::find_if(setup_.channels.begin(), setup_.channels.end(),
                               [](const IioChannel& c) { return c.name == "timestamp"; });
  TimestampNs t = iio_raw_int(record, *it);
  // A stamp nearer CLOCK_REALTIME than CLOCK_MONOTONIC is a realtime stamp: move it.
  const TimestampNs real_now = rx_ns + real_offset_ns;
  if (std::abs(static_cast<double>(t) - static_cast<double>(real_now)) <
      std::abs(static_cast<double>(t) - static_cast<double>(rx_ns)))
    t -= real_offset_ns;
  if (t < rx_ns - kMaxAge || t > rx_ns + kMaxAhead) return std::nullopt;
  if (last_t_ && t <= *last_t_) return std::nullopt;
  return t;
}

void IioImuDriver::Decoder::emit(const std::uint8_t* record, TimestampNs t) {
  ImuSample imu;
  MagSample mag;
  imu.t_ns = mag.t_ns = t;
  bool finite = true;
  for (const IioChannel& c : setup_.channels) {
    if (c.name == "timestamp") continue;
    const std::string type = channel_type(c.name);
    const double v = iio_value(record, c);
    finite = finite && std::isfinite(v);
    const int axis = c.name.back() - 'x';
    if (axis < 0 || axis > 2) continue;
    if (type == "accel") imu.a_B[axis] = v;
    if (type == "anglvel") imu.w_B[axis] = v;
    if (type == "magn") mag.m_B[axis] = v * kGaussToMicrotesla;
  }
  if (!finite) {
    ++stats_.bad_records;
    return;
  }
  ++stats_.records;
  last_t_ = t;
  if (setup_.has_imu && callbacks_.on_imu) {
    ++stats_.imu_samples;
    callbacks_.on_imu(imu);
  }
  if (setup_.has_mag && callbacks_.on_mag) {
    ++stats_.mag_samples;
    callbacks_.on_mag(mag);
  }
}

void IioImuDriver::Decoder::feed(const std::uint8_t* bytes, std::size_t n, TimestampNs rx_ns,
                                 TimestampNs now_real_ns) {
  const std::size_t size = setup_.scan_bytes;
  if (size == 0) return;
  pending_.insert(pending_.end(), bytes, bytes + n);
  const TimestampNs real_offset = now_real_ns - rx_ns;
  // Without timestamps: the last complete record was read now, earlier ones one sample
  // period apart before it.
  const DurationNs period = setup_.sampling_frequency_hz > 0
                                ? static_cast<DurationNs>(1e9 / setup_.sampling_frequency_hz)
                                : 0;
  std::size_t pos = 0;
  while (pending_.size() - pos >= size) {
    const std::size_t remaining_records = (pending_.size() - pos) / size;
    const TimestampNs rx_k = setup_.has_timestamp
                                 ? rx_ns
                                 : rx_ns - static_cast<DurationNs>(remaining_records - 1) * period;
    std::optional<TimestampNs> t = record_time(pending_.data() + pos, rx_k, real_offset);
    if (!t && setup_.has_timestamp) {
      // Out of step (bytes lost or inserted)? Find the shift at which a record lines up.
      std::size_t shift = 0;
      for (std::size_t d = 1; d < size && pos + d + size <= pending_.size(); ++d)
        if (record_time(pending_.data() + pos + d, rx_k, real_offset)) {
          shift = d;
          break;
        }
      if (shift) {
        stats_.garbage_bytes += shift;
        pos += shift;
        continue;
      }
      if (pending_.size() - pos < 2 * size) break;  // wait for more bytes to decide
      ++stats_.bad_records;
      pos += size;
      continue;
    }
    if (!t) t = rx_k;
    if (!setup_.has_timestamp && last_t_ && *t <= *last_t_) t = *last_t_ + 1;
    emit(pending_.data() + pos, *t);
    pos += size;
  }
  pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(pos));
  if (!pending_.empty()) ++stats_.partial_reads;
}

// ---- the thread ----

IioImuDriver::IioImuDriver(IioDriverConfig config, IioDriverCallbacks callbacks)
    : config_(std::move(config)), callbacks_(std::move(callbacks)) {}

IioImuDriver::~IioImuDriver() { stop(); }

void IioImuDriver::start() {
  stopping_ = false;
  thread_ = std::thread([this] { loop(); });
}

void IioImuDriver::stop() {
  {
    std::lock_guard<std::mutex> lock(stop_mutex_);
    stopping_ = true;
  }
  stop_cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

IioDriverStats IioImuDriver::stats() const {
  std::lock_guard<std::mutex> lock(stats_mutex_);
  return stats_;
}

bool IioImuDriver::sleep_for(DurationNs d) {
  std::unique_lock<std::mutex> lock(stop_mutex_);
  return !stop_cv_.wait_for(lock, std::chrono::nanoseconds(d), [this] { return stopping_.load(); });
}

void IioImuDriver::set_state(LinkState s, const std::string& detail) {
  if (state_.exchange(s) == s) return;  // logged once per change
  const std::string dev = config_.paths.dev.string();
  switch (s) {
    case LinkState::kOpen:
      spdlog::info("{}: {} open ({})", config_.label, dev, detail);
      break;
    case LinkState::kLost:
      spdlog::warn("{}: {} lost ({}), reconnecting", config_.label, dev, detail);
      break;
    case LinkState::kCannotOpen:
      spdlog::warn("{}: cannot open: {}; retrying", config_.label, detail);
      break;
    case LinkState::kClosed:
      spdlog::info("{}: {} closed", config_.label, dev);
      break;
  }
}

void IioImuDriver::loop() {
  DurationNs backoff = config_.min_backoff_ns;
  std::vector<std::uint8_t> buffer(16384);
  const fs::path enable = fs::is_directory(config_.paths.sysfs / "buffer")
                              ? config_.paths.sysfs / "buffer" / "enable"
                              : config_.paths.sysfs / "buffer0" / "enable";
  while (!stopping_) {
    std::string error;
    std::optional<IioScanSetup> setup = setup_iio_scan(config_, true, error);
    int fd = -1;
    if (setup) {
      fd = ::open(config_.paths.dev.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
      if (fd < 0) error = config_.paths.dev.string() + ": " + std::strerror(errno);
    }
    if (fd < 0) {
      if (setup && !setup->prepared) write_attr(enable, "0");
      {
        std::lock_guard<std::mutex> lock(stats_mutex_);
        ++stats_.open_failures;
      }
      set_state(LinkState::kCannotOpen, error);
      if (!sleep_for(backoff)) break;
      backoff = std::min(backoff * 2, config_.max_backoff_ns);
      continue;
    }
    {
      std::lock_guard<std::mutex> lock(stats_mutex_);
      ++stats_.opens;
    }
    backoff = config_.min_backoff_ns;
    std::ostringstream what;
    what << setup->name << ", " << setup->scan_bytes << "-byte records"
         << (setup->has_imu ? ", accel+anglvel" : "") << (setup->has_mag ? ", magn" : "")
         << (setup->has_timestamp ? ", timestamp" : ", no timestamp") << ", "
         << setup->sampling_frequency_hz << " Hz";
    set_state(LinkState::kOpen, what.str());
    const bool prepared = setup->prepared;  // left enabled at close, as it was found
    Decoder decoder(std::move(*setup), callbacks_, stats_);
    std::string lost;
    while (!stopping_ && lost.empty()) {
      pollfd p{fd, POLLIN, 0};
      const int r = ::poll(&p, 1, config_.poll_timeout_ms);
      if (r < 0) {
        if (errno != EINTR) lost = std::string("poll: ") + std::strerror(errno);
        continue;
      }
      if (r == 0) continue;
      if (p.revents & POLLIN) {
        const ssize_t n = ::read(fd, buffer.data(), buffer.size());
        const TimestampNs rx = clock_ns(CLOCK_MONOTONIC);
        const TimestampNs real = clock_ns(CLOCK_REALTIME);
        if (n > 0) {
          std::lock_guard<std::mutex> lock(stats_mutex_);
          decoder.feed(buffer.data(), static_cast<std::size_t>(n), rx, real);
          continue;
        }
        if (n == 0) {
          lost = "end of file";
        } else if (errno != EAGAIN && errno != EINTR) {
          lost = std::strerror(errno);
        }
        continue;
      }
      if (p.revents & (POLLHUP | POLLERR | POLLNVAL)) lost = "hang-up";
    }
    ::close(fd);
    if (!prepared) write_attr(enable, "0");
    if (!lost.empty()) {
      {
        std::lock_guard<std::mutex> lock(stats_mutex_);
        ++stats_.disconnects;
      }
      set_state(LinkState::kLost, lost);
      if (!sleep_for(backoff)) break;
    }
  }
  set_state(LinkState::kClosed, {});
}

}  // namespace geoposed::drivers
