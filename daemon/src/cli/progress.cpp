#include "cli/progress.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <ostream>

namespace geoposed::cli {

bool progress_wanted(bool quiet) { return !quiet && ::isatty(STDERR_FILENO) == 1; }

std::int64_t monotonic_ns() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

Progress::Progress(std::string prefix, bool enabled, std::ostream& out, Clock clock,
                   std::int64_t period_ns)
    : prefix_(std::move(prefix)),
      enabled_(enabled),
      out_(out),
      clock_(std::move(clock)),
      period_ns_(period_ns) {
  start_ns_ = last_ns_ = clock_();
}

void Progress::print(std::string_view text) {
  if (!enabled_) return;
  last_ns_ = clock_();
  out_ << prefix_ << ": " << text << '\n' << std::flush;
}

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const long s = std::lround(seconds);
  char buf[48];
  if (s < 60)
    std::snprintf(buf, sizeof buf, "%ld s", s);
  else if (s < 3600)
    std::snprintf(buf, sizeof buf, "%ld min %02ld s", s / 60, s % 60);
  else
    std::snprintf(buf, sizeof buf, "%ld h %02ld min", s / 3600, s / 60 % 60);
  return buf;
}

}  // namespace geoposed::cli
