// IioImuDriver on a fake sysfs tree (TempDir) with a FIFO as the character device:
// setup from sysfs, decoding, split and garbage input, device loss and return.

#include "geoposed/drivers/iio_imu_driver.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <map>
#include <mutex>
#include <thread>

#include "fake_iio.hpp"
#include "temp_dir.hpp"

namespace geoposed::drivers {
namespace {

using namespace geoposed::testing;
namespace fs = std::filesystem;

TimestampNs realtime_now_ns() {
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<TimestampNs>(ts.tv_sec) * kNanosecondsPerSecond + ts.tv_nsec;
}

struct Collected {
  std::mutex mu;
  std::vector<ImuSample> imu;
  std::vector<MagSample> mag;
  IioDriverCallbacks callbacks() {
    return {[this](const ImuSample& s) {
              std::lock_guard lock(mu);
              imu.push_back(s);
            },
            [this](const MagSample& s) {
              std::lock_guard lock(mu);
              mag.push_back(s);
            }};
  }
  std::size_t imu_count() {
    std::lock_guard lock(mu);
    return imu.size();
  }
};

template <typename F>
bool wait_until(F done, int timeout_ms = 5000) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (std::chrono::steady_clock::now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return done();
}

class IioDriver : public ::testing::Test {
 protected:
  void SetUp() override {
    auto channels = imu_channels();
    channels.push_back({"temp", 7, "le:s16/16>>0", true});  // enabled: must be turned off
    make_fake_iio(sysfs(), dev(), "bmi160", channels, imu_scales());
    config_.paths = {sysfs(), dev()};
    config_.min_backoff_ns = 20'000'000;
    config_.max_backoff_ns = 50'000'000;
    config_.poll_timeout_ms = 20;
  }
  fs::path sysfs() const { return dir_ / "sys/iio:device0"; }
  fs::path dev() const { return dir_ / "dev/iio:device0"; }
  IioScanSetup setup() {
    std::string error;
    auto s = setup_iio_scan(config_, true, error);
    EXPECT_TRUE(s) << error;
    return s ? *s : IioScanSetup{};
  }
  TempDir dir_;
  IioDriverConfig config_;
};

TEST_F(IioDriver, SetupConfiguresTheBufferFromSysfs) {
  config_.sampling_frequency_hz = 400;
  config_.buffer_length = 256;
  const IioScanSetup s = setup();
  EXPECT_EQ(s.name, "bmi160");
  EXPECT_TRUE(s.has_imu);
  EXPECT_FALSE(s.has_mag);
  EXPECT_TRUE(s.has_timestamp);
  EXPECT_EQ(s.scan_bytes, 24u);
  ASSERT_EQ(s.channels.size(), 7u);  // temp disabled
  EXPECT_EQ(s.channels[0].name, "accel_x");
  EXPECT_DOUBLE_EQ(s.channels[0].scale, kAccelScale);
  EXPECT_DOUBLE_EQ(s.channels[3].scale, kAnglvelScale);
  EXPECT_EQ(s.channels[6].byte_offset, 16u);
  EXPECT_TRUE(s.timestamp_clock_monotonic);
  EXPECT_EQ(s.sampling_frequency_hz, 400);
  const fs::path se = sysfs() / "scan_elements";
  EXPECT_EQ(read_attr_file(se / "in_accel_x_en"), "1");
  EXPECT_EQ(read_attr_file(se / "in_timestamp_en"), "1");
  EXPECT_EQ(read_attr_file(se / "in_temp_en"), "0");
  EXPECT_EQ(read_attr_file(sysfs() / "current_timestamp_clock"), "monotonic");
  EXPECT_EQ(read_attr_file(sysfs() / "buffer/length"), "256");
  EXPECT_EQ(read_attr_file(sysfs() / "buffer/enable"), "1");
}

// The buffer as systemd/60-geoposed-iio.rules leaves it (under geoposed.service /sys is
// read-only): enabled, with every element the driver reads on. The fixture's temp
// element stays on too (the rule does not know it): decoded past.
void prepare_like_the_udev_rule(const fs::path& sysfs) {
  for (const char* el : {"accel_x", "accel_y", "accel_z", "anglvel_x", "anglvel_y", "anglvel_z",
                         "timestamp"})
    write_attr_file(sysfs / "scan_elements" / (std::string("in_") + el + "_en"), "1");
  write_attr_file(sysfs / "current_timestamp_clock", "monotonic");
  write_attr_file(sysfs / "buffer/enable", "1");
}


TEST_F(IioDriver, APreparedBufferIsUsedAsItIsWithoutAWriteToSysfs) {
  prepare_like_the_udev_rule(sysfs());
  config_.sampling_frequency_hz = 400;  // differs from the device's 200: not applied, warned
  config_.buffer_length = 512;
  age_files(sysfs());
  const auto before = snapshot(sysfs());
  const IioScanSetup s = setup();
  EXPECT_TRUE(s.prepared);
  EXPECT_TRUE(s.has_imu);
  EXPECT_TRUE(s.has_timestamp);
  EXPECT_TRUE(s.timestamp_clock_monotonic);
  EXPECT_EQ(s.sampling_frequency_hz, 200);  // as found
  ASSERT_EQ(s.channels.size(), 8u);         // temp, left on, is in the layout
  EXPECT_EQ(s.channels[7].name, "temp");
  EXPECT_EQ(s.scan_bytes, 32u);
  const auto after = snapshot(sysfs());
  ASSERT_EQ(after.size(), before.size());
  for (const auto& [file, was] : before) {
    SCOPED_TRACE(file);
    EXPECT_EQ(after.at(file).second, was.second);
    EXPECT_EQ(after.at(file).first, was.first) << "written";
  }
}

TEST_F(IioDriver, ABufferEnabledWithoutAnElementItReadsIsSetUpAgain) {
  prepare_like_the_udev_rule(sysfs());
  write_attr_file(sysfs() / "scan_elements/in_timestamp_en", "0");
  config_.sampling_frequency_hz = 400;
  const IioScanSetup s = setup();  // the fake tree is writable: reconfigured
  EXPECT_FALSE(s.prepared);
  EXPECT_TRUE(s.has_timestamp);
  ASSERT_EQ(s.channels.size(), 7u);
  EXPECT_EQ(s.sampling_frequency_hz, 400);
  EXPECT_EQ(read_attr_file(sysfs() / "scan_elements/in_timestamp_en"), "1");
  EXPECT_EQ(read_attr_file(sysfs() / "scan_elements/in_temp_en"), "0");
  EXPECT_EQ(read_attr_file(sysfs() / "buffer/enable"), "1");
}

TEST_F(IioDriver, PerChannelScaleWinsOverTheSharedOne) {
  write_attr_file(sysfs() / "in_accel_z_scale", "0.5");
  const IioScanSetup s = setup();
  EXPECT_DOUBLE_EQ(s.channels[1].scale, kAccelScale);
  EXPECT_DOUBLE_EQ(s.channels[2].scale, 0.5);
}

TEST_F(IioDriver, AScaleOrOffsetThatIsNotANumberIsAnErrorNotAScaleOfOne) {
  for (const char* bad : {"nan", "inf", "0", "-0.1", "0.5x", ""}) {
    SCOPED_TRACE(bad);
    write_attr_file(sysfs() / "in_accel_z_scale", bad);
    std::string error;
    EXPECT_FALSE(setup_iio_scan(config_, true, error));
    EXPECT_NE(error.find("in_accel_z_scale"), std::string::npos) << error;
    EXPECT_NE(error.find("is not a number > 0"), std::string::npos) << error;
  }
  fs::remove(sysfs() / "in_accel_z_scale");
  write_attr_file(sysfs() / "in_anglvel_offset", "nan");
  std::string error;
  EXPECT_FALSE(setup_iio_scan(config_, true, error));
  EXPECT_NE(error.find("in_anglvel_offset: 'nan' is not a finite number"), std::string::npos)
      << error;
  write_attr_file(sysfs() / "in_anglvel_offset", "-3");  // a negative offset is fine
  EXPECT_TRUE(setup_iio_scan(config_, true, error)) << error;
}

TEST_F(IioDriver, SetupErrorsNameTheAttribute) {
  std::string error;
  write_attr_file(sysfs() / "scan_elements/in_anglvel_y_type", "le:s16/13>>0");
  EXPECT_FALSE(setup_iio_scan(config_, true, error));
  EXPECT_NE(error.find("in_anglvel_y_type"), std::string::npos) << error;
  fs::remove_all(sysfs() / "scan_elements");
  EXPECT_FALSE(setup_iio_scan(config_, true, error));
  EXPECT_NE(error.find("scan_elements"), std::string::npos) << error;
  IioDriverConfig missing = config_;
  missing.paths.sysfs = dir_ / "sys/iio:device9";
  EXPECT_FALSE(setup_iio_scan(missing, true, error));
  EXPECT_NE(error.find("iio:device9"), std::string::npos) << error;
}

TEST_F(IioDriver, FindsADeviceByName) {
  make_fake_iio(dir_ / "sys/iio:device1", {}, "ak8975", mag_channels(), {{"magn", "0.0015"}});
  const auto p = find_iio_device("", "ak8975", dir_ / "sys", dir_ / "dev");
  ASSERT_TRUE(p);
  EXPECT_EQ(p->sysfs, dir_ / "sys/iio:device1");
  EXPECT_EQ(p->dev, dir_ / "dev/iio:device1");
  EXPECT_FALSE(find_iio_device("", "nothing", dir_ / "sys", dir_ / "dev"));
  EXPECT_EQ(find_iio_device("iio:device0", "", dir_ / "sys", dir_ / "dev")->sysfs, sysfs());
}

TEST_F(IioDriver, DecodesRecordsSplitAnyWay) {
  Collected got;
  IioDriverCallbacks cb = got.callbacks();
  IioDriverStats stats;
  IioImuDriver::Decoder decoder(setup(), cb, stats);
  const TimestampNs now = monotonic_now_ns();
  std::vector<std::uint8_t> bytes;
  for (int k = 0; k < 10; ++k) {
    const double a[3] = {0.1 * k, -0.2, 9.81};
    const double w[3] = {0.01, -0.02 * k, 0.5};
    const auto r = imu_record(a, w, now - 100'000'000 + k * 5'000'000);
    bytes.insert(bytes.end(), r.begin(), r.end());
  }
  // In odd-sized pieces: records cross reads.
  for (std::size_t i = 0; i < bytes.size(); i += 7)
    decoder.feed(bytes.data() + i, std::min<std::size_t>(7, bytes.size() - i), now,
                 realtime_now_ns());
  ASSERT_EQ(got.imu.size(), 10u);
  EXPECT_GT(stats.partial_reads, 0u);
  EXPECT_EQ(stats.records, 10u);
  EXPECT_EQ(decoder.pending(), 0u);
  for (int k = 0; k < 10; ++k) {
    const ImuSample& s = got.imu[static_cast<std::size_t>(k)];
    EXPECT_EQ(s.t_ns, now - 100'000'000 + k * 5'000'000);
    EXPECT_NEAR(s.a_B.x(), 0.1 * k, kAccelScale);
    EXPECT_NEAR(s.a_B.z(), 9.81, kAccelScale);
    EXPECT_NEAR(s.w_B.y(), -0.02 * k, kAnglvelScale);
    EXPECT_NEAR(s.w_B.z(), 0.5, kAnglvelScale);
  }
}

TEST_F(IioDriver, GarbageIsSkippedAndCountedAndRecordsLineUpAgain) {
  Collected got;
  IioDriverCallbacks cb = got.callbacks();
  IioDriverStats stats;
  IioImuDriver::Decoder decoder(setup(), cb, stats);
  const TimestampNs now = monotonic_now_ns();
  const double a[3] = {0, 0, 9.81}, w[3] = {0, 0, 0};
  std::vector<std::uint8_t> bytes;
  auto add = [&](const std::vector<std::uint8_t>& r) {
    bytes.insert(bytes.end(), r.begin(), r.end());
  };
  add(imu_record(a, w, now - 50'000'000));
  add({0xde, 0xad, 0xbe, 0xef, 0x55});  // 5 stray bytes
  for (int k = 1; k <= 5; ++k) add(imu_record(a, w, now - 50'000'000 + k * 5'000'000));
  add(imu_record(a, w, now - 60'000'000));  // goes back in time: dropped
  add(imu_record(a, w, now + 10'000'000));
  std::vector<std::uint8_t> noise(24 * 3);
  for (std::size_t i = 0; i < noise.size(); ++i) noise[i] = static_cast<std::uint8_t>(i * 37 + 11);
  add(noise);  // a burst of noise, record-sized
  add(imu_record(a, w, now + 20'000'000));
  add(imu_record(a, w, now + 25'000'000));
  decoder.feed(bytes.data(), bytes.size(), now, realtime_now_ns());
  ASSERT_EQ(got.imu.size(), 9u);
  EXPECT_EQ(stats.garbage_bytes, 5u);
  EXPECT_GE(stats.bad_records, 4u);  // the one back in time and the noise
  for (std::size_t i = 1; i < got.imu.size(); ++i) EXPECT_GT(got.imu[i].t_ns, got.imu[i - 1].t_ns);
  EXPECT_EQ(got.imu.back().t_ns, now + 25'000'000);
}

// Issue 16: one record stamped 0.5 s after its read time was taken, and the 100 good
// records after it were dropped as "not after the previous one". A record is stamped
// before it is read: one more than 50 ms ahead is the bad one.
TEST_F(IioDriver, ARecordStampedAheadOfItsReadIsDroppedAloneNotTheGoodOnesAfterIt) {
  Collected got;
  IioDriverCallbacks cb = got.callbacks();
  IioDriverStats stats;
  IioImuDriver::Decoder decoder(setup(), cb, stats);
  const TimestampNs now = monotonic_now_ns();
  const double a[3] = {0, 0, 9.81}, w[3] = {0, 0, 0};
  auto feed = [&](TimestampNs t, TimestampNs rx) {
    const auto r = imu_record(a, w, t);
    decoder.feed(r.data(), r.size(), rx, realtime_now_ns());
  };
  feed(now - 10'000'000, now);
  feed(now + 500'000'000, now + 1'000'000);  // 0.5 s ahead of its read: the bad one
  for (int k = 0; k < 5; ++k) feed(now + k * 5'000'000, now + k * 5'000'000 + 1'000'000);
  ASSERT_EQ(got.imu.size(), 6u);
  EXPECT_EQ(stats.bad_records, 1u);
  EXPECT_EQ(got.imu.back().t_ns, now + 20'000'000);
}

TEST_F(IioDriver, RealtimeStampsAreMovedOntoTheMonotonicClock) {
  Collected got;
  IioDriverCallbacks cb = got.callbacks();
  IioDriverStats stats;
  IioImuDriver::Decoder decoder(setup(), cb, stats);
  const TimestampNs mono = monotonic_now_ns(), real = realtime_now_ns();
  const double a[3] = {0, 0, 9.81}, w[3] = {0, 0, 0};
  const auto r = imu_record(a, w, real - 3'000'000);  // 3 ms ago, on CLOCK_REALTIME
  decoder.feed(r.data(), r.size(), mono, real);
  ASSERT_EQ(got.imu.size(), 1u);
  EXPECT_EQ(got.imu[0].t_ns, mono - 3'000'000);
}

TEST_F(IioDriver, WithoutTimestampsTimesComeFromTheReadSpacedByTheRate) {
  auto channels = imu_channels();
  channels.pop_back();
  make_fake_iio(dir_ / "sys/iio:device2", {}, "nots", channels, imu_scales(), false, "100");
  config_.paths.sysfs = dir_ / "sys/iio:device2";
  const IioScanSetup s = setup();
  EXPECT_FALSE(s.has_timestamp);
  EXPECT_EQ(s.scan_bytes, 12u);
  Collected got;
  IioDriverCallbacks cb = got.callbacks();
  IioDriverStats stats;
  IioImuDriver::Decoder decoder(s, cb, stats);
  const double a[3] = {0, 0, 9.81}, w[3] = {0, 0, 0};
  std::vector<std::uint8_t> bytes;
  for (int k = 0; k < 3; ++k) {
    auto r = imu_record(a, w, 0);
    bytes.insert(bytes.end(), r.begin(), r.begin() + 12);
  }
  decoder.feed(bytes.data(), bytes.size(), 1'000'000'000, 0);
  ASSERT_EQ(got.imu.size(), 3u);
  EXPECT_EQ(got.imu[0].t_ns, 980'000'000);
  EXPECT_EQ(got.imu[2].t_ns, 1'000'000'000);
}

TEST_F(IioDriver, MagnetometerInMicrotesla) {
  make_fake_iio(dir_ / "sys/iio:device1", {}, "ak8975", mag_channels(), {{"magn", "0.0015"}});
  config_.paths.sysfs = dir_ / "sys/iio:device1";
  const IioScanSetup s = setup();
  EXPECT_TRUE(s.has_mag);
  EXPECT_FALSE(s.has_imu);
  EXPECT_EQ(s.scan_bytes, 16u);
  Collected got;
  IioDriverCallbacks cb = got.callbacks();
  IioDriverStats stats;
  IioImuDriver::Decoder decoder(s, cb, stats);
  const TimestampNs now = monotonic_now_ns();
  const double m[3] = {21.0, -1.5, -43.0};
  const auto r = mag_record(m, now);
  decoder.feed(r.data(), r.size(), now, realtime_now_ns());
  ASSERT_EQ(got.mag.size(), 1u);
  EXPECT_TRUE(got.imu.empty());
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(got.mag[0].m_B[i], m[i], kMagnScaleGauss * 100);
}

TEST_F(IioDriver, ThreadReadsTheDeviceSurvivesItsLossAndReopens) {
  Collected got;
  IioImuDriver driver(config_, got.callbacks());
  driver.start();
  const double a[3] = {0, 0, 9.81}, w[3] = {0, 0, 0};
  auto write_some = [&](int n) {
    const int fd = ::open(dev().c_str(), O_WRONLY);  // waits for the driver to open it
    ASSERT_GE(fd, 0);
    for (int k = 0; k < n; ++k) {
      const auto r = imu_record(a, w, monotonic_now_ns());
      ASSERT_TRUE(write_all(fd, r.data(), r.size()));
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    ::close(fd);  // the device goes away
  };
  write_some(20);
  ASSERT_TRUE(wait_until([&] { return got.imu_count() == 20; })) << got.imu_count();
  ASSERT_TRUE(wait_until([&] { return driver.stats().disconnects == 1; }));
  write_some(10);  // back again
  ASSERT_TRUE(wait_until([&] { return got.imu_count() == 30; })) << got.imu_count();
  EXPECT_GE(driver.stats().opens, 2u);
  // The device's sysfs directory disappears (driver unbound) and the device hangs up:
  // no crash; it retries, with backoff, and says it cannot open.
  ASSERT_TRUE(wait_until([&] { return driver.stats().disconnects == 2; }));
  fs::remove_all(sysfs());
  ASSERT_TRUE(wait_until([&] {
    const int fd = ::open(dev().c_str(), O_WRONLY | O_NONBLOCK);  // ENXIO unless it is open
    if (fd >= 0) ::close(fd);
    return driver.stats().open_failures >= 2;
  }));
  EXPECT_EQ(driver.link_state(), IioImuDriver::LinkState::kCannotOpen);
  driver.stop();
  EXPECT_EQ(driver.link_state(), IioImuDriver::LinkState::kClosed);
  EXPECT_EQ(got.imu_count(), 30u);
}

// The driver's thread on a prepared buffer: read, the device lost and reopened, stopped:
// the buffer is still enabled and was never written; one it set up itself it disables.
TEST_F(IioDriver, APreparedBufferIsLeftEnabledAtStop) {
  prepare_like_the_udev_rule(sysfs());
  age_files(sysfs());
  const auto before = snapshot(sysfs());
  {
    Collected got;
    IioImuDriver driver(config_, got.callbacks());
    driver.start();
    const int fd = ::open(dev().c_str(), O_WRONLY);  // waits for the driver to open it
    ASSERT_GE(fd, 0);
    const double a[3] = {0, 0, 9.81}, w[3] = {0.01, 0, 0};
    for (int k = 0; k < 10; ++k) {
      auto r = imu_record(a, w, monotonic_now_ns());
      r.resize(32, 0);  // temp (s16 at byte 24) and the padding
      ASSERT_TRUE(write_all(fd, r.data(), r.size()));
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    ::close(fd);
    ASSERT_TRUE(wait_until([&] { return got.imu_count() == 10; })) << got.imu_count();
    ASSERT_TRUE(wait_until([&] { return driver.stats().opens >= 2; }));  // reopened
    driver.stop();
  }
  EXPECT_EQ(read_attr_file(sysfs() / "buffer/enable"), "1");
  EXPECT_EQ(snapshot(sysfs()), before);

  write_attr_file(sysfs() / "scan_elements/in_timestamp_en", "0");  // not prepared now
  {
    Collected got;
    IioImuDriver driver(config_, got.callbacks());
    driver.start();
    ASSERT_TRUE(wait_until([&] { return driver.stats().opens >= 1; }));
    EXPECT_EQ(read_attr_file(sysfs() / "buffer/enable"), "1");
    driver.stop();
  }
  EXPECT_EQ(read_attr_file(sysfs() / "buffer/enable"), "0");
}

}  // namespace
}  // namespace geoposed::drivers
