#pragma once
// Logging setup for the daemon (spdlog): to stderr by default, to the journal (with
// priorities) when stderr is connected to it ($JOURNAL_STREAM, as systemd sets it), and
// a rate limiter for messages that repeat, such as sensor errors at sample rate.

#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <unordered_map>

#include "geoposed/core/time.hpp"

namespace geoposed::service {

/// Installs the default logger "geoposed" at `level` ("trace" ... "off"). With
/// `to_journal` unset, the journal is used when $JOURNAL_STREAM matches stderr.
/// Also routes protobuf's own log lines to the logger (install_protobuf_log_handler).
void configure_logging(const std::string& level, int to_journal = -1);

/// protobuf writes a line to stderr for every string field that is not UTF-8, and a
/// client's frame can carry any number of them (the parse fails and the session reports
/// the protocol error once): routed to the default logger at debug level (a FATAL one at
/// error), so a hostile client cannot fill the journal. Idempotent.
void install_protobuf_log_handler();

/// Lets a message with a given key through at most `burst` times per `period`; at the
/// end of a period it reports how many were suppressed. Thread-safe.
///   if (auto n = limiter.allow("gnss0 checksum")) spdlog::warn("... {}", ...);
/// A key's period starts at its first occurrence after the previous period ended.
class LogRateLimiter {
 public:
  /// The clock periods are measured on: CLOCK_MONOTONIC by default; tests inject their own.
  using NowFn = std::function<TimestampNs()>;

  explicit LogRateLimiter(DurationNs period_ns = 10 * kNanosecondsPerSecond, int burst = 5,
                          NowFn now = monotonic_now)
      : period_ns_(period_ns), burst_(burst), now_(std::move(now)) {}

  /// True when this occurrence should be logged. `suppressed` receives the number of
  /// occurrences swallowed since the last one logged (to say "N more suppressed").
  bool allow(const std::string& key, std::uint64_t* suppressed = nullptr);

 private:
  struct Entry {
    TimestampNs window_start = 0;
    int count = 0;
    std::uint64_t suppressed = 0;
  };
  DurationNs period_ns_;
  int burst_;
  NowFn now_;
  std::mutex mu_;
  std::unordered_map<std::string, Entry> entries_;
};

}  // namespace geoposed::service
