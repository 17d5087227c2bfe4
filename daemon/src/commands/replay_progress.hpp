#pragma once
// ReplayProgress: `geoposed replay`'s progress lines (cli::Progress): how much of the
// session was read, of how much, at what speed. Fed from the replay's reader thread
// (ReplayOptions::on_enqueue) with each sample; prints at most a line a second.

#include <fmt/format.h>

#include <algorithm>
#include <optional>
#include <string>

#include "cli/progress.hpp"
#include "geoposed/core/samples.hpp"
#include "geoposed/core/session.hpp"

namespace geoposed::commands {

/// The latest timestamp [ns] in the session's data files, from the last line of each
/// (the files are in time order): the end a progress line measures against. nullopt when
/// no file has a readable last line. Reads at most a few KiB of each file.
std::optional<TimestampNs> session_end_ns(const SessionLayout& layout);

class ReplayProgress {
 public:
  ReplayProgress(cli::Progress& progress, std::optional<TimestampNs> end_ns)
      : progress_(progress), end_ns_(end_ns) {}

  /// A sample entered the pipeline (reader thread).
  void on_sample(const Sample& s) {
    const TimestampNs t = timestamp_of(s);
    if (!first_ns_) first_ns_ = t;
    progress_.tick([&] { return line(t); });
  }

 private:
  std::string line(TimestampNs t) const {
    const double done_s = (t - *first_ns_) * 1e-9;
    const double wall_s = progress_.elapsed_ns() * 1e-9;
    const std::string speed = wall_s > 0 ? fmt::format(", {:.1f}x real time", done_s / wall_s) : "";
    if (end_ns_ && *end_ns_ > *first_ns_) {
      const double total_s = (*end_ns_ - *first_ns_) * 1e-9;
      return fmt::format("{:.0f} of {:.0f} s of the session ({:.0f} %){}", done_s, total_s,
                         100 * std::min(1.0, done_s / total_s), speed);
    }
    return fmt::format("{:.0f} s of the session{}", done_s, speed);
  }

  cli::Progress& progress_;
  std::optional<TimestampNs> end_ns_;
  std::optional<TimestampNs> first_ns_;
};

}  // namespace geoposed::commands
