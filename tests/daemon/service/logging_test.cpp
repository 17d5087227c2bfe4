// LogRateLimiter: bursts pass, repeats are counted and reported with the next one. On an
// injected clock: the periods are exact, nothing waits on the wall clock.

#include <gtest/gtest.h>

#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include <sstream>

#include "geoposed/service/logging.hpp"
#include "geoposed/v1/geoposed.pb.h"

namespace geoposed::service {
namespace {

constexpr DurationNs kMs = 1'000'000;

TEST(LogRateLimiter, LetsABurstThroughThenCountsWhatItSuppresses) {
  TimestampNs now = 1'000 * kMs;
  LogRateLimiter limiter(50 * kMs, 3, [&] { return now; });
  int passed = 0;
  for (int i = 0; i < 10; ++i) passed += limiter.allow("gnss0 checksum") ? 1 : 0;
  EXPECT_EQ(passed, 3);
  EXPECT_TRUE(limiter.allow("imu0 gap"));  // keys are independent
  now += 49 * kMs;                         // still the same period
  EXPECT_FALSE(limiter.allow("gnss0 checksum"));
  now += 1 * kMs;  // the period is over: a new burst, told what was swallowed
  std::uint64_t suppressed = 0;
  EXPECT_TRUE(limiter.allow("gnss0 checksum", &suppressed));
  EXPECT_EQ(suppressed, 8u);
  EXPECT_TRUE(limiter.allow("gnss0 checksum", &suppressed));
  EXPECT_EQ(suppressed, 0u);
  EXPECT_TRUE(limiter.allow("gnss0 checksum"));
  EXPECT_FALSE(limiter.allow("gnss0 checksum"));  // the new burst of 3 is used up
}

TEST(LogRateLimiter, APeriodStartsAtTheFirstOccurrenceAfterTheLastEnded) {
  TimestampNs now = 0;
  LogRateLimiter limiter(10 * kMs, 1, [&] { return now; });
  EXPECT_TRUE(limiter.allow("k"));
  now = 25 * kMs;  // two periods later, nothing in between
  EXPECT_TRUE(limiter.allow("k"));
  now = 34 * kMs;  // within the period started at 25 ms
  EXPECT_FALSE(limiter.allow("k"));
  now = 35 * kMs;
  std::uint64_t suppressed = 0;
  EXPECT_TRUE(limiter.allow("k", &suppressed));
  EXPECT_EQ(suppressed, 1u);
}

// A string field that is not UTF-8 (what a hostile client's frame carries) makes protobuf
// log; the line goes to the daemon's logger at debug level, not to stderr.
TEST(ProtobufLogs, GoToTheLoggerAtDebugLevel) {
  std::ostringstream out;
  auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(out);
  auto logger = std::make_shared<spdlog::logger>("protobuf-test", sink);
  logger->set_level(spdlog::level::debug);
  const auto previous = spdlog::default_logger();
  spdlog::set_default_logger(logger);
  install_protobuf_log_handler();
  geoposed::v1::ServerHello hello;
  hello.set_software_version(std::string("\xff\xfe", 2));
  const std::string bytes = hello.SerializeAsString();
  geoposed::v1::ServerHello back;
  EXPECT_FALSE(back.ParseFromString(bytes));  // proto3: a string must be UTF-8
  logger->flush();
  const std::string text = out.str();
  EXPECT_NE(text.find("protobuf: "), std::string::npos) << text;
  EXPECT_NE(text.find("UTF-8"), std::string::npos) << text;
  EXPECT_NE(text.find("[debug]"), std::string::npos) << text;
  spdlog::set_default_logger(previous);
}

}  // namespace
}  // namespace geoposed::service
