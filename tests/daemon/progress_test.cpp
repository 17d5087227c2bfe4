// cli::Progress on an injected clock: at most a line per period, none before the first
// period, none at all when disabled, the text built only when a line is printed.

#include "cli/progress.hpp"

#include <gtest/gtest.h>

#include <sstream>

namespace geoposed::cli {
namespace {

constexpr std::int64_t kSecond = 1'000'000'000;

struct FakeClock {
  std::int64_t now = 5 * kSecond;
  Progress::Clock fn() {
    return [this] { return now; };
  }
};

TEST(Progress, OneLinePerPeriodAtMost) {
  FakeClock clock;
  std::ostringstream out;
  Progress p("geoposed replay", true, out, clock.fn());
  int built = 0;
  auto text = [&] { return "line " + std::to_string(++built); };
  EXPECT_FALSE(p.tick(text));  // work shorter than a period prints nothing
  clock.now += kSecond - 1;
  EXPECT_FALSE(p.tick(text));
  EXPECT_EQ(built, 0);  // the text is not built when no line is due
  clock.now += 1;
  EXPECT_TRUE(p.tick(text));
  EXPECT_FALSE(p.tick(text));  // same instant: not again
  clock.now += kSecond / 2;
  EXPECT_FALSE(p.tick(text));
  clock.now += 3 * kSecond;  // a long step: one line, not one per missed period
  EXPECT_TRUE(p.tick(text));
  EXPECT_FALSE(p.tick(text));
  EXPECT_EQ(out.str(), "geoposed replay: line 1\ngeoposed replay: line 2\n");
  EXPECT_EQ(p.elapsed_ns(), kSecond * 9 / 2);
}

TEST(Progress, PrintRestartsThePeriod) {
  FakeClock clock;
  std::ostringstream out;
  Progress p("x", true, out, clock.fn());
  clock.now += 2 * kSecond;
  p.print("done");
  EXPECT_FALSE(p.due());
  clock.now += kSecond;
  EXPECT_TRUE(p.due());
  EXPECT_EQ(out.str(), "x: done\n");
}

TEST(Progress, DisabledPrintsNothingAndNeverReadsTheClockForDue) {
  int reads = 0;
  std::int64_t now = 0;
  std::ostringstream out;
  Progress p("x", false, out, [&] {
    ++reads;
    return now;
  });
  const int after_construction = reads;
  int built = 0;
  for (int i = 0; i < 10; ++i) {
    now += kSecond;
    EXPECT_FALSE(p.tick([&] { return std::to_string(++built); }));
  }
  p.print("done");
  EXPECT_EQ(out.str(), "");
  EXPECT_EQ(built, 0);
  EXPECT_EQ(reads, after_construction);
}

TEST(Progress, CustomPeriod) {
  FakeClock clock;
  std::ostringstream out;
  Progress p("x", true, out, clock.fn(), 10);
  clock.now += 10;
  EXPECT_TRUE(p.tick([] { return "a"; }));
  clock.now += 9;
  EXPECT_FALSE(p.due());
}

TEST(Progress, WantedNeverWhenQuiet) { EXPECT_FALSE(progress_wanted(true)); }

TEST(FormatDuration, SecondsMinutesHours) {
  EXPECT_EQ(format_duration(0.4), "0 s");
  EXPECT_EQ(format_duration(59.4), "59 s");
  EXPECT_EQ(format_duration(65), "1 min 05 s");
  EXPECT_EQ(format_duration(3720), "1 h 02 min");
  EXPECT_EQ(format_duration(-1), "?");
}

}  // namespace
}  // namespace geoposed::cli
