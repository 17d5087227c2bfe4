#include "geoposed/pipeline/pacer.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

namespace geoposed::pipeline {
namespace {

/// A fake clock: sleeping advances it. `stop_after_sleeps`: the stop predicate turns
/// true after that many sleeps (as a SIGTERM during a wait would).
struct FakeClock {
  TimestampNs now = 5'000;
  std::vector<TimestampNs> sleeps;
  std::size_t stop_after_sleeps = 0;  // 0: never
  Pacer pacer(double speed) {
    return Pacer(
        speed, [this] { return now; },
        [this](TimestampNs until) {
          sleeps.push_back(until);
          now = until;
        },
        [this] { return stop_after_sleeps != 0 && sleeps.size() >= stop_after_sleeps; });
  }
  /// The longest single sleep, from the time it started.
  TimestampNs longest_sleep(TimestampNs start) const {
    TimestampNs longest = 0, from = start;
    for (TimestampNs until : sleeps) {
      longest = std::max(longest, until - from);
      from = until;
    }
    return longest;
  }
};

constexpr TimestampNs kSessionT0 = 1'403'636'579'763'555'584;  // a real host clock (~1.4e18)

TEST(Pacer, RealTimeWaitsForSessionTime) {
  FakeClock clock;
  Pacer p = clock.pacer(1.0);
  p.wait_for(1'000'000);  // first sample: released at once, sets the reference
  p.wait_for(1'500'000);  // due 0.5 ms later
  p.wait_for(1'500'000);  // same time: no further wait
  p.wait_for(3'000'000);
  EXPECT_EQ(clock.sleeps, (std::vector<TimestampNs>{5'000 + 500'000, 5'000 + 2'000'000}));
}

TEST(Pacer, SpeedScalesTheWait) {
  FakeClock clock;
  Pacer p = clock.pacer(4.0);
  p.wait_for(0);
  p.wait_for(4'000'000);
  ASSERT_EQ(clock.sleeps.size(), 1u);
  EXPECT_EQ(clock.sleeps[0], 5'000 + 1'000'000);
}

TEST(Pacer, NoWaitWhenBehindOrUnpaced) {
  FakeClock clock;
  Pacer p = clock.pacer(1.0);
  p.wait_for(0);
  clock.now += 10'000'000;  // the consumer was slow: we are behind schedule
  p.wait_for(1'000'000);
  EXPECT_TRUE(clock.sleeps.empty());
  double speed = 0;
  ASSERT_TRUE(parse_speed("max", speed));
  Pacer fast = clock.pacer(speed);
  EXPECT_TRUE(fast.unpaced());
  fast.wait_for(0);
  fast.wait_for(1'000'000'000);
  EXPECT_TRUE(clock.sleeps.empty());
}

TEST(Pacer, FarFutureSampleIsNotWaitedOut) {
  // An IMU row 1e15 ns (11.6 days) ahead, then the session goes on where it was: the
  // jump is not waited out, the pacer re-anchors at it and again at the jump back.
  FakeClock clock;
  Pacer p = clock.pacer(1.0);
  p.wait_for(kSessionT0);
  p.wait_for(kSessionT0 + 5'000'000);  // 5 ms: waited
  EXPECT_EQ(clock.sleeps, (std::vector<TimestampNs>{5'000 + 5'000'000}));
  const TimestampNs before = clock.now;
  p.wait_for(kSessionT0 + 1'000'000'000'000'000);
  EXPECT_EQ(clock.now, before) << "slept for the far-future sample";
  EXPECT_EQ(p.gaps_skipped(), 1u);
  EXPECT_EQ(p.last_gap_from_ns(), kSessionT0 + 5'000'000);
  EXPECT_EQ(p.last_gap_to_ns(), kSessionT0 + 1'000'000'000'000'000);
  // Re-anchored: the next sample 10 ms on is due 10 ms after the far one was released.
  p.wait_for(kSessionT0 + 1'000'000'000'000'000 + 10'000'000);
  EXPECT_EQ(clock.now, before + 10'000'000);
}

TEST(Pacer, StrayEarlyFirstSampleCostsNoWait) {
  // A pps0 row "100" read first, then the streams at ~1.4e18: no sleep of 44 years.
  FakeClock clock;
  Pacer p = clock.pacer(1.0);
  p.wait_for(100);
  p.wait_for(kSessionT0);
  for (int k = 1; k <= 400; ++k) p.wait_for(kSessionT0 + k * 5'000'000);  // 2 s of IMU
  EXPECT_EQ(p.gaps_skipped(), 1u);
  EXPECT_EQ(clock.now - 5'000, 2'000'000'000) << "paced the 2 s after the jump, nothing more";
  EXPECT_LE(clock.longest_sleep(5'000), kSleepSlice);
}

TEST(Pacer, GapsUpToTheBoundAreWaitedInSlices) {
  FakeClock clock;
  Pacer p = clock.pacer(1.0);
  p.wait_for(0);
  p.wait_for(kMaxPacedGap);  // exactly the bound: a real pause, waited out
  EXPECT_EQ(p.gaps_skipped(), 0u);
  EXPECT_EQ(clock.now, 5'000 + kMaxPacedGap);
  EXPECT_EQ(clock.sleeps.size(), static_cast<std::size_t>(kMaxPacedGap / kSleepSlice));
  EXPECT_LE(clock.longest_sleep(5'000), kSleepSlice);
  p.wait_for(2 * kMaxPacedGap + 1);  // 1 ns beyond: skipped
  EXPECT_EQ(p.gaps_skipped(), 1u);
  EXPECT_EQ(clock.now, 5'000 + kMaxPacedGap);
}

TEST(Pacer, StopEndsAWait) {
  FakeClock clock;
  clock.stop_after_sleeps = 3;
  Pacer p = clock.pacer(0.001);  // 1 ms of session = 1 s of wall time
  EXPECT_TRUE(p.wait_for(0));
  EXPECT_FALSE(p.wait_for(4'000'000'000));  // due 4e6 s later; stopped after 3 slices
  EXPECT_EQ(clock.sleeps.size(), 3u);
  EXPECT_EQ(clock.now, 5'000 + 3 * kSleepSlice);
  // A stop that is already there: no sleep at all.
  EXPECT_FALSE(p.wait_for(4'000'000'001));
  EXPECT_EQ(clock.sleeps.size(), 3u);
}

TEST(Pacer, GapsAreCountedUnpacedToo) {
  // The count is a property of the session, not of the speed (summary.json).
  FakeClock clock;
  double speed = 0;
  ASSERT_TRUE(parse_speed("max", speed));
  Pacer p = clock.pacer(speed);
  p.wait_for(100);
  p.wait_for(kSessionT0);
  p.wait_for(kSessionT0 + 1);
  EXPECT_EQ(p.gaps_skipped(), 1u);
  EXPECT_TRUE(clock.sleeps.empty());
}

TEST(Pacer, ParseSpeed) {
  double s = 0;
  EXPECT_TRUE(parse_speed("1", s));
  EXPECT_EQ(s, 1.0);
  EXPECT_TRUE(parse_speed("0.5", s));
  EXPECT_EQ(s, 0.5);
  for (const char* bad : {"", "0", "-1", "fast", "2x", "inf", "nan"})
    EXPECT_FALSE(parse_speed(bad, s)) << bad;
}

}  // namespace
}  // namespace geoposed::pipeline
