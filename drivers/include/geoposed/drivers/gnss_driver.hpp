#pragma once
// GnssDriver: the live GNSS receiver. Owns a reader thread (serial port -> lines ->
// EpochAssembler -> fixes) and, when given a PpsSource, a PPS thread feeding the same
// assembler, so fixes are exactly what `geoposed gnss decode` makes of the same lines.
//
// The device may vanish (USB receiver unplugged) and return: the reader then closes the
// port and retries opening it with exponential backoff (min_backoff doubling up to
// max_backoff, reset by a successful open), waiting between attempts (no busy loop), and
// logs once per state change (opened / lost / cannot open), not once per attempt. The
// waits go through an injectable BackoffWaitFn (as pipeline::Pacer's clock is
// injectable), so tests see every wait without depending on the wall clock.
//
// Callbacks run on the driver's threads, under its lock: keep them short (push into a
// queue). start() once; stop() (or the destructor) joins the threads.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>

#include "geoposed/core/gnss_fix.hpp"
#include "geoposed/core/samples.hpp"
#include "geoposed/drivers/nmea/epoch_assembler.hpp"
#include "geoposed/drivers/pps_source.hpp"
#include "geoposed/drivers/serial_port.hpp"

namespace geoposed::drivers {

struct GnssDriverConfig {
  SerialConfig serial;
  nmea::EpochAssemblerConfig assembler;
  DurationNs min_backoff_ns = 100'000'000;
  DurationNs max_backoff_ns = 5 * kNanosecondsPerSecond;
  int poll_timeout_ms = 100;
  std::size_t max_line_length = 256;
};

struct GnssDriverCallbacks {
  std::function<void(const GnssFix&)> on_fix;
  std::function<void(const NmeaSentence&)> on_sentence;  ///< every line, for recording
  std::function<void(const PpsEdge&)> on_pps;
};

/// Waits `d` ns between two attempts to open the device (and after a PPS error); returns
/// false when the driver is stopping and the thread should end. Called on the driver's
/// threads. The default waits on CLOCK_MONOTONIC and returns false as soon as stop() is
/// called; an injected one must return within a bounded time (stop() joins the threads).
using BackoffWaitFn = std::function<bool(DurationNs d)>;

class GnssDriver {
 public:
  /// `backoff_wait` empty: the default (host clock, ended by stop()).
  GnssDriver(GnssDriverConfig config, GnssDriverCallbacks callbacks,
             std::unique_ptr<PpsSource> pps = nullptr, BackoffWaitFn backoff_wait = {});
  ~GnssDriver();
  GnssDriver(const GnssDriver&) = delete;
  GnssDriver& operator=(const GnssDriver&) = delete;

  void start();
  /// Stops the threads; the epoch in progress is flushed to on_fix.
  void stop();

  enum class LinkState { kClosed, kOpen, kLost, kCannotOpen };
  LinkState link_state() const { return state_.load(); }
  std::uint64_t opens() const { return opens_.load(); }
  std::uint64_t open_failures() const { return open_failures_.load(); }
  std::uint64_t hangups() const { return hangups_.load(); }
  /// Parser and epoch counters (a copy, taken under the lock).
  nmea::ParserStats parser_stats() const;

 private:
  void reader_loop();
  void pps_loop();
  void set_state(LinkState s, const std::string& detail);
  bool wait_for_stop(DurationNs d);  // the default BackoffWaitFn: false when stopping
  bool backoff(DurationNs d);        // through backoff_wait_; false when stopping

  GnssDriverConfig config_;
  GnssDriverCallbacks callbacks_;
  std::unique_ptr<PpsSource> pps_;
  BackoffWaitFn backoff_wait_;
  mutable std::mutex mutex_;  // guards assembler_ and the callbacks
  nmea::EpochAssembler assembler_;
  std::mutex stop_mutex_;
  std::condition_variable stop_cv_;
  std::atomic<bool> stopping_{false};
  std::atomic<LinkState> state_{LinkState::kClosed};
  std::atomic<std::uint64_t> opens_{0}, open_failures_{0}, hangups_{0};
  std::thread reader_, pps_thread_;
};

}  // namespace geoposed::drivers
