#pragma once
// IioImuDriver: an IMU (and/or magnetometer) through the Linux IIO buffered interface.
//
// Setup, from the device's sysfs directory (/sys/bus/iio/devices/iio:deviceN): a buffer
// found enabled with every element below that the device has (prepared beforehand: the
// udev rule systemd/60-geoposed-iio.rules) is used as it is, nothing written to sysfs,
// and left enabled at close. Otherwise:
//   buffer/enable <- 0 (scan elements can only change while the buffer is off);
//   scan_elements/ (or buffer0/ on kernels >= 5.11 without it): in_accel_{x,y,z},
//   in_anglvel_{x,y,z}, in_magn_{x,y,z} and in_timestamp are enabled (`_en` <- 1), any
//   other enabled element is disabled (and, if it stays on, decoded past); `_type` and
//   `_index` of each enabled element give the record layout (iio_scan.hpp); scales
//   from in_<ch>_scale or the shared in_<type>_scale (1 when absent: processed units),
//   offsets likewise; current_timestamp_clock <- "monotonic" when writable;
//   sampling_frequency and buffer/length when configured; buffer/enable <- 1. Then
//   the character device (/dev/iio:deviceN) is read non-blocking with poll().
//
// Output: accel (m/s^2) + anglvel (rad/s) as ImuSample, magn (Gauss in IIO, x100 to
// uT) as MagSample, in the sensor's own axes (the body frame is the IMU's axes; a
// separate magnetometer is assumed aligned with it). Times are CLOCK_MONOTONIC: the
// in_timestamp value (a realtime stamp, the kernel's default clock when the attribute
// cannot be set, is recognised by comparison with both clocks and moved onto
// CLOCK_MONOTONIC); without a timestamp channel, the read time, earlier records of the
// same read spaced back by 1/sampling_frequency.
//
// Robustness: records split across reads are reassembled (counted as partial reads).
// A record whose timestamp is implausible (more than 5 s before or 1 s after now, or
// not after the previous one) is garbage: the reader looks for the byte shift at which
// records line up again (the skipped bytes counted), else drops the record (counted).
// End of file, a hang-up or ENODEV (device unplugged, driver unbound) closes the device
// and reopens it with exponential backoff, re-reading sysfs; logged once per change.
//
// Callbacks run on the driver's thread: keep them short (push into a queue).

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "geoposed/core/samples.hpp"
#include "geoposed/core/time.hpp"
#include "geoposed/drivers/iio_scan.hpp"

namespace geoposed::drivers {

/// Where an IIO device lives.
struct IioDevicePaths {
  std::filesystem::path sysfs;  ///< e.g. /sys/bus/iio/devices/iio:device0
  std::filesystem::path dev;    ///< e.g. /dev/iio:device0
};

/// `device` ("iio:device0") or, when empty, the device whose sysfs `name` is `name`,
/// below `sysfs_root` (/sys/bus/iio/devices) and `dev_root` (/dev). Empty when no
/// device has that name; a device given by number is returned whether or not it exists.
std::optional<IioDevicePaths> find_iio_device(
    const std::string& device, const std::string& name,
    const std::filesystem::path& sysfs_root = "/sys/bus/iio/devices",
    const std::filesystem::path& dev_root = "/dev");

struct IioDriverConfig {
  IioDevicePaths paths;
  std::string label = "imu0";        ///< names the device in log lines
  double sampling_frequency_hz = 0;  ///< 0: leave as it is
  unsigned buffer_length = 0;        ///< 0: leave as it is
  DurationNs min_backoff_ns = 100'000'000;
  DurationNs max_backoff_ns = 5 * kNanosecondsPerSecond;
  int poll_timeout_ms = 100;
};

/// What setup found: the record layout and the device's properties.
struct IioScanSetup {
  std::string name;                  ///< sysfs `name`
  std::vector<IioChannel> channels;  ///< in record order, with byte offsets
  std::size_t scan_bytes = 0;
  bool has_imu = false;  ///< accel x,y,z and anglvel x,y,z
  bool has_mag = false;  ///< magn x,y,z
  bool has_timestamp = false;
  bool timestamp_clock_monotonic = false;  ///< current_timestamp_clock set (or read) as monotonic
  /// The buffer was found enabled with every element the driver reads (set up before the
  /// driver: the udev rule): used as it is, nothing written, left enabled at close.
  bool prepared = false;
  double sampling_frequency_hz = 0;        ///< as read back, 0 when unknown
};

/// Configures the device's buffer from sysfs as described above (without enabling it
/// when `enable` is false). On failure returns nullopt and says why in `error`.
std::optional<IioScanSetup> setup_iio_scan(const IioDriverConfig& config, bool enable,
                                           std::string& error);

struct IioDriverCallbacks {
  std::function<void(const ImuSample&)> on_imu;
  std::function<void(const MagSample&)> on_mag;
};

struct IioDriverStats {
  std::uint64_t records = 0;  ///< complete records decoded
  std::uint64_t imu_samples = 0;
  std::uint64_t mag_samples = 0;
  std::uint64_t partial_reads = 0;  ///< reads that ended inside a record
  std::uint64_t garbage_bytes = 0;  ///< bytes skipped to line records up again
  std::uint64_t bad_records = 0;    ///< records dropped (implausible time or value)
  std::uint64_t opens = 0, open_failures = 0, disconnects = 0;
};

class IioImuDriver {
 public:
  IioImuDriver(IioDriverConfig config, IioDriverCallbacks callbacks);
  ~IioImuDriver();  ///< stop()
  IioImuDriver(const IioImuDriver&) = delete;
  IioImuDriver& operator=(const IioImuDriver&) = delete;

  void start();
  void stop();  ///< joins the thread; the buffer is disabled again unless it was found prepared

  enum class LinkState { kClosed, kOpen, kLost, kCannotOpen };
  LinkState link_state() const { return state_.load(); }
  IioDriverStats stats() const;

  /// Decoding without a thread or device (the reader loop uses it; tests too): appends
  /// `bytes` read at host time `rx_ns` (CLOCK_MONOTONIC) and emits every complete
  /// record. `now_real_ns` is CLOCK_REALTIME at about the same instant.
  class Decoder {
   public:
    Decoder(IioScanSetup setup, IioDriverCallbacks& callbacks, IioDriverStats& stats)
        : setup_(std::move(setup)), callbacks_(callbacks), stats_(stats) {}
    void feed(const std::uint8_t* bytes, std::size_t n, TimestampNs rx_ns, TimestampNs now_real_ns);
    std::size_t pending() const { return pending_.size(); }

   private:
    std::optional<TimestampNs> record_time(const std::uint8_t* record, TimestampNs rx_ns,
                                           TimestampNs real_offset_ns) const;
    void emit(const std::uint8_t* record, TimestampNs t);

    IioScanSetup setup_;
    IioDriverCallbacks& callbacks_;
    IioDriverStats& stats_;
    std::vector<std::uint8_t> pending_;
    std::optional<TimestampNs> last_t_;
  };

 private:
  void loop();
  void set_state(LinkState s, const std::string& detail);
  bool sleep_for(DurationNs d);  // false when stopping

  IioDriverConfig config_;
  IioDriverCallbacks callbacks_;
  mutable std::mutex stats_mutex_;
  IioDriverStats stats_;
  std::mutex stop_mutex_;
  std::condition_variable stop_cv_;
  std::atomic<bool> stopping_{false};
  std::atomic<LinkState> state_{LinkState::kClosed};
  std::thread thread_;
};

}  // namespace geoposed::drivers
