// Integration: a writer thread plays a session's gnss0/nmea.txt into a pty at real pace
// (the gaps between its receive times); the live GnssDriver's fixes must match
// `geoposed gnss decode` of the same file.

#include <pty.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <sstream>
#include <thread>

#include "geoposed/drivers/gnss_driver.hpp"
#include "geoposed/drivers/nmea/tpv_json.hpp"
#include "run.hpp"
#include "temp_dir.hpp"
#include "tpv_compare.hpp"

namespace geoposed::testing {
namespace {

using namespace std::chrono_literals;

TEST(GnssSessionPty, LiveDriverMatchesDecode) {
  const std::string session = std::string(GEOPOSED_DRIVERS_TEST_DATA) + "/session_nmea.txt";
  const RunResult decoded = run({GEOPOSED_BINARY, "gnss", "decode", session});
  ASSERT_EQ(decoded.exit_code, 0) << decoded.err;
  const auto expected = tpv_lines(decoded.out);
  ASSERT_EQ(expected.size(), 24u);

  int master = -1, slave = -1;
  char name[256] = {0};
  ASSERT_EQ(openpty(&master, &slave, name, nullptr, nullptr), 0);

  std::mutex m;
  std::condition_variable cv;
  std::vector<GnssFix> fixes;
  std::size_t sentences = 0;
  drivers::GnssDriverConfig config;
  config.serial.path = name;
  config.serial.baud = 115200;
  drivers::GnssDriverCallbacks callbacks;
  callbacks.on_fix = [&](const GnssFix& f) {
    std::lock_guard<std::mutex> l(m);
    fixes.push_back(f);
  };
  callbacks.on_sentence = [&](const NmeaSentence&) {
    std::lock_guard<std::mutex> l(m);
    ++sentences;
    cv.notify_all();
  };
  drivers::GnssDriver driver(config, callbacks);
  driver.start();
  for (int i = 0; i < 500 && driver.link_state() != drivers::GnssDriver::LinkState::kOpen; ++i)
    std::this_thread::sleep_for(10ms);
  ASSERT_EQ(driver.link_state(), drivers::GnssDriver::LinkState::kOpen);
  ::close(slave);

  std::size_t written = 0;  // lines
  std::thread writer([&] {
    std::istringstream in(read_file(session));
    std::string line;
    std::int64_t first_rx = -1;
    const auto start = std::chrono::steady_clock::now();
    while (std::getline(in, line)) {
      const std::size_t sp = line.find(' ');
      const std::int64_t rx = std::stoll(line.substr(0, sp));
      if (first_rx < 0) first_rx = rx;
      std::this_thread::sleep_until(start + std::chrono::nanoseconds(rx - first_rx));
      const std::string out = line.substr(sp + 1) + "\r\n";
      if (::write(master, out.data(), out.size()) != static_cast<ssize_t>(out.size())) return;
      ++written;
    }
  });
  writer.join();
  {  // the reader has drained the pty: every line written has reached the driver
    std::unique_lock<std::mutex> l(m);
    EXPECT_TRUE(cv.wait_for(l, 10s, [&] { return sentences >= written; }))
        << sentences << " of " << written << " lines";
  }
  driver.stop();  // flushes the last epoch
  ::close(master);

  ASSERT_EQ(fixes.size(), expected.size());
  for (std::size_t i = 0; i < fixes.size(); ++i) {
    std::string json;
    drivers::nmea::append_tpv_json(fixes[i], std::nullopt, json);
    expect_same_tpv(nlohmann::json::parse(json), expected[i], "fix " + std::to_string(i));
    EXPECT_EQ(fixes[i].time_source, GnssTimeSource::kReceiveTime);
  }
  EXPECT_EQ(driver.parser_stats().rejected(), 4u);
}

}  // namespace
}  // namespace geoposed::testing
