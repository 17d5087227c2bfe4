// IIO on real hardware. Runs where /sys/bus/iio/devices/iio:device* exists; without
// one (CI, containers) it skips and says so. Read-only by default: every scan element
// `_type` the kernel shows must parse. With GEOPOSED_IIO_IMU=iio:deviceN (an IMU the
// test may reconfigure) it also reads that device until 10 samples came (up to 5 s):
// samples arrive, stamped on CLOCK_MONOTONIC close to now.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include "geoposed/drivers/iio_imu_driver.hpp"

namespace geoposed::drivers {
namespace {
namespace fs = std::filesystem;

std::vector<fs::path> iio_devices() {
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/sys/bus/iio/devices", ec))
    if (e.path().filename().string().rfind("iio:device", 0) == 0) out.push_back(e.path());
  return out;
}

TEST(IioHardware, EveryScanElementTypeParses) {
  const auto devices = iio_devices();
  if (devices.empty())
    GTEST_SKIP() << "no /sys/bus/iio/devices/iio:device* on this machine: no IIO sensor";
  int parsed = 0;
  for (const fs::path& d : devices) {
    for (const char* sub : {"scan_elements", "buffer0"}) {
      std::error_code ec;
      for (const auto& e : fs::directory_iterator(d / sub, ec)) {
        const std::string f = e.path().filename().string();
        if (f.size() < 5 || f.compare(f.size() - 5, 5, "_type") != 0) continue;
        std::ifstream in(e.path());
        std::string text;
        std::getline(in, text);
        std::string why;
        EXPECT_TRUE(parse_iio_scan_type(text, &why)) << e.path() << ": " << why;
        ++parsed;
      }
    }
  }
  if (parsed == 0) GTEST_SKIP() << "IIO devices present, but none with a buffer";
}

TEST(IioHardware, ReadsTheConfiguredImu) {
  const char* device = std::getenv("GEOPOSED_IIO_IMU");
  if (!device)
    GTEST_SKIP() << "set GEOPOSED_IIO_IMU=iio:deviceN to read a real IMU (it is reconfigured)";
  IioDriverConfig config;
  config.paths = *find_iio_device(device, "");
  std::atomic<int> samples{0};
  std::atomic<TimestampNs> last{0};
  IioImuDriver driver(config, {[&](const ImuSample& s) {
                                 ++samples;
                                 last = s.t_ns;
                               },
                               {}});
  driver.start();
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (samples.load() < 10 && std::chrono::steady_clock::now() < end)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));  // a bounded wait for samples
  driver.stop();
  ASSERT_GT(samples.load(), 0) << "no samples from " << device << " (needs a trigger?)";
  EXPECT_LE(std::llabs(monotonic_now() - last.load()), 2 * kNanosecondsPerSecond);
}

}  // namespace
}  // namespace geoposed::drivers
