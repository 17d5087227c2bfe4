#pragma once
// Progress lines for long work (simulate, bench batches, replays): a line at most once a
// second on stderr, only when stderr is a terminal and --quiet was not given, so that
// logs and pipes stay clean (docs/cli.md "Progress").

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <string>
#include <string_view>

namespace geoposed::cli {

/// Whether progress lines are wanted: not `quiet`, and standard error is a terminal.
bool progress_wanted(bool quiet);

/// CLOCK_MONOTONIC in nanoseconds: the default clock of Progress.
std::int64_t monotonic_ns();

/// Prints "<prefix>: <text>" lines, at most one per `period_ns` on its clock, when
/// enabled; nothing at all when not. The clock is injected so that tests drive it.
/// Invariants: two lines are at least `period_ns` apart; the first is due one period
/// after construction, so work shorter than a period prints no line. One thread
/// calls it (not synchronised).
class Progress {
 public:
  using Clock = std::function<std::int64_t()>;  ///< monotonic time [ns]

  Progress(std::string prefix, bool enabled, std::ostream& out, Clock clock = monotonic_ns,
           std::int64_t period_ns = 1'000'000'000);

  bool enabled() const { return enabled_; }
  /// Nanoseconds since construction on the clock.
  std::int64_t elapsed_ns() const { return clock_() - start_ns_; }
  /// True when a line is due: enabled and a period has passed since the last line (or
  /// construction). Reads the clock only when enabled.
  bool due() const { return enabled_ && clock_() - last_ns_ >= period_ns_; }
  /// Prints the line `make_text()` returns when one is due; `make_text` is called only
  /// then. Returns whether a line was printed.
  template <class MakeText>
  bool tick(MakeText&& make_text) {
    if (!due()) return false;
    print(make_text());
    return true;
  }
  /// Prints a line now when enabled (e.g. "done"), and starts a new period.
  void print(std::string_view text);

 private:
  std::string prefix_;
  bool enabled_;
  std::ostream& out_;
  Clock clock_;
  std::int64_t period_ns_;
  std::int64_t start_ns_ = 0;
  std::int64_t last_ns_ = 0;
};

/// "12 s", "4 min 05 s", "1 h 02 min": a duration for progress lines.
std::string format_duration(double seconds);

}  // namespace geoposed::cli
