#include "geoposed/core/time.hpp"

#include <gtest/gtest.h>

namespace geoposed {
namespace {

TEST(Time, FormatSecondsIsExact) {
  EXPECT_EQ(format_seconds(1403636579763555584), "1403636579.763555584");
  EXPECT_EQ(format_seconds(0), "0.000000000");
  EXPECT_EQ(format_seconds(5), "0.000000005");
  EXPECT_EQ(format_seconds(-1), "-0.000000001");
  EXPECT_EQ(format_seconds(-1'500'000'000), "-1.500000000");
}

TEST(Time, ParseSecondsIsExactAndInvertsFormat) {
  TimestampNs t = 0;
  ASSERT_TRUE(parse_seconds("1403636579.763555584", t));
  EXPECT_EQ(t, 1403636579763555584);
  ASSERT_TRUE(parse_seconds("12", t));
  EXPECT_EQ(t, 12'000'000'000);
  ASSERT_TRUE(parse_seconds("12.5", t));
  EXPECT_EQ(t, 12'500'000'000);
  ASSERT_TRUE(parse_seconds("-0.000000001", t));
  EXPECT_EQ(t, -1);
  ASSERT_TRUE(parse_seconds("1.0000000019", t));  // 10th digit truncated
  EXPECT_EQ(t, 1'000'000'001);
  for (TimestampNs v : {TimestampNs{0}, TimestampNs{1}, TimestampNs{-7}, TimestampNs{999'999'999},
                        TimestampNs{1403636579763555584}}) {
    ASSERT_TRUE(parse_seconds(format_seconds(v), t));
    EXPECT_EQ(t, v);
  }
}

TEST(Time, ParseSecondsRejectsGarbage) {
  TimestampNs t = 0;
  for (const char* bad :
       {"", ".", "abc", "1.2.3", "1e9", "1,5", "--1", "12a", "99999999999999999999"})
    EXPECT_FALSE(parse_seconds(bad, t)) << bad;
}

TEST(Time, FromSecondsRounds) {
  EXPECT_EQ(from_seconds(1.5), 1'500'000'000);
  EXPECT_EQ(from_seconds(-0.0000000014), -1);
  EXPECT_DOUBLE_EQ(to_seconds(2'500'000'000), 2.5);
}

TEST(Time, MonotonicNowDoesNotGoBack) {
  const TimestampNs a = monotonic_now();
  const TimestampNs b = monotonic_now();
  EXPECT_GT(a, 0);
  EXPECT_GE(b, a);
}

}  // namespace
}  // namespace geoposed
