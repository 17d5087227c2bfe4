#pragma once
// Pacer: releases session samples no faster than `speed` times the session clock.
//
// Replay uses it for `--speed F`: sample k is released when the wall clock has advanced
// (t_k - t_anchor) / F since the anchor sample. Speed "max" (infinity) never waits.
// Pacing only delays; it never reorders or drops, so results do not depend on the speed.
//
// Two things keep one bad timestamp from stalling a paced replay:
//   - A jump of the session clock by more than `max_gap` (default kMaxPacedGap) from one
//     sample to the next is not waited out: the pacer re-anchors at the later sample and
//     counts the gap. Counted at every speed (also "max"), so the count depends on the
//     session only.
//   - A wait ends early when the stop predicate turns true (SIGTERM): the pacer sleeps in
//     slices of at most kSleepSlice and checks it between them.

#include <cmath>
#include <cstdint>
#include <functional>
#include <string>

#include "geoposed/core/time.hpp"

namespace geoposed::pipeline {

/// Session-clock gaps longer than this are skipped when pacing (5 s: far longer than
/// any sensor period, so a paced replay of a healthy session is never re-anchored, and
/// a stray far-future timestamp costs at most this long a wait at --speed 1).
inline constexpr DurationNs kMaxPacedGap = 5 * kNanosecondsPerSecond;
/// The longest single sleep: how late a wait notices its stop predicate.
inline constexpr DurationNs kSleepSlice = 50'000'000;

class Pacer {
 public:
  /// `now` and `sleep_until` default to CLOCK_MONOTONIC; tests inject their own.
  using NowFn = std::function<TimestampNs()>;
  using SleepUntilFn = std::function<void(TimestampNs)>;
  /// True when waiting should end now (e.g. a stop signal came); may be empty.
  using StopFn = std::function<bool()>;

  explicit Pacer(double speed, StopFn stop = {});
  Pacer(double speed, NowFn now, SleepUntilFn sleep_until, StopFn stop = {},
        DurationNs max_gap = kMaxPacedGap);

  /// Waits until the sample at session time `t_ns` is due. Returns false when the wait
  /// was cut short by the stop predicate, true otherwise.
  bool wait_for(TimestampNs t_ns);

  bool unpaced() const { return !std::isfinite(speed_); }
  /// Forward jumps of the session clock longer than max_gap seen so far (not waited out).
  std::uint64_t gaps_skipped() const { return gaps_skipped_; }
  /// The last jump counted in gaps_skipped(): from `last_gap_from_ns` to `last_gap_to_ns`.
  TimestampNs last_gap_from_ns() const { return gap_from_; }
  TimestampNs last_gap_to_ns() const { return gap_to_; }

 private:
  double speed_;
  NowFn now_;
  SleepUntilFn sleep_until_;
  StopFn stop_;
  DurationNs max_gap_;
  bool started_ = false;
  TimestampNs last_t_ = 0;          // the previous sample's session time
  TimestampNs session_anchor_ = 0;  // session time released at wall_anchor_
  TimestampNs wall_anchor_ = 0;
  std::uint64_t gaps_skipped_ = 0;
  TimestampNs gap_from_ = 0, gap_to_ = 0;
};

/// Parses a `--speed` value: a positive number, or "max" (= infinity).
/// Returns false on anything else.
bool parse_speed(const std::string& text, double& speed);

}  // namespace geoposed::pipeline
