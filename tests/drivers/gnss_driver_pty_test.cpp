// SerialPort and GnssDriver on pseudo-terminals (openpty): partial writes, bursts,
// garbage, hang-up (master closed) and the device path vanishing and returning (a
// symlink removed and re-pointed at a new pty), PPS injected through a fake source.

#include <fcntl.h>
#include <pty.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <mutex>
#include <thread>

#include "geoposed/drivers/gnss_driver.hpp"
#include "geoposed/drivers/serial_port.hpp"
#include "nmea_test_util.hpp"
#include "temp_dir.hpp"

namespace geoposed::drivers {
namespace {

using namespace std::chrono_literals;
using testing::with_checksum;

/// One pty pair; the master is the "receiver" side.
struct Pty {
  int master = -1, slave = -1;
  std::string slave_path;
  Pty() {
    char name[256] = {0};
    if (openpty(&master, &slave, name, nullptr, nullptr) != 0) throw std::runtime_error("openpty");
    slave_path = name;
  }
  ~Pty() { close(); }
  void close_slave() {
    if (slave >= 0) ::close(slave);
    slave = -1;
  }
  void close() {
    close_slave();
    if (master >= 0) ::close(master);
    master = -1;
  }
  void write(const std::string& s) const {
    std::size_t off = 0;
    while (off < s.size()) {
      const ssize_t n = ::write(master, s.data() + off, s.size() - off);
      if (n <= 0) throw std::runtime_error("pty write");
      off += static_cast<std::size_t>(n);
    }
  }
};

/// Collects what the driver calls back with.
struct Sink {
  std::mutex m;
  std::condition_variable cv;
  std::vector<NmeaSentence> sentences;
  std::vector<GnssFix> fixes;
  std::vector<PpsEdge> edges;
  GnssDriverCallbacks callbacks() {
    GnssDriverCallbacks c;
    c.on_fix = [this](const GnssFix& f) {
      std::lock_guard<std::mutex> l(m);
      fixes.push_back(f);
      cv.notify_all();
    };
    c.on_sentence = [this](const NmeaSentence& s) {
      std::lock_guard<std::mutex> l(m);
      sentences.push_back(s);
      cv.notify_all();
    };
    c.on_pps = [this](const PpsEdge& e) {
      std::lock_guard<std::mutex> l(m);
      edges.push_back(e);
      cv.notify_all();
    };
    return c;
  }
  template <typename Pred>
  bool wait(Pred pred, std::chrono::milliseconds timeout = 5000ms) {
    std::unique_lock<std::mutex> l(m);
    return cv.wait_for(l, timeout, [&] { return pred(*this); });
  }
};

template <typename Pred>
bool wait_until(Pred pred, std::chrono::milliseconds timeout = 5000ms) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(5ms);
  }
  return pred();
}

/// The driver's back-off waits, recorded instead of waited out: the first `free` return
/// at once; the next one holds the driver until release() (bounded, so a failed test
/// cannot hang in stop()), so it neither spins nor depends on the wall clock.
class RecordedBackoff {
 public:
  explicit RecordedBackoff(std::size_t free) : free_(free) {}
  BackoffWaitFn fn() {
    return [this](DurationNs d) {
      std::unique_lock<std::mutex> l(m_);
      waits_.push_back(d);
      cv_.notify_all();
      if (waits_.size() > free_) cv_.wait_for(l, 10s, [&] { return released_; });
      return true;
    };
  }
  /// Waits (bounded) until the driver has asked for `n` waits; returns them.
  std::vector<DurationNs> wait_for(std::size_t n) {
    std::unique_lock<std::mutex> l(m_);
    cv_.wait_for(l, 5s, [&] { return waits_.size() >= n; });
    return waits_;
  }
  void release() {
    std::lock_guard<std::mutex> l(m_);
    released_ = true;
    cv_.notify_all();
  }

 private:
  const std::size_t free_;
  std::mutex m_;
  std::condition_variable cv_;
  std::vector<DurationNs> waits_;
  bool released_ = false;
};

/// Bytes written to the pty that the driver has not read yet (its slave's input queue).
int unread(const Pty& pty) {
  int n = -1;
  return ::ioctl(pty.slave, FIONREAD, &n) == 0 ? n : -1;
}

std::string gga(int second) {
  char t[32];
  std::snprintf(t, sizeof t, "1200%02d.00", second);
  return with_checksum(std::string("GPGGA,") + t +
                       ",4717.11399,N,00833.91590,E,1,08,1.01,499.6,M,48.0,M,,") +
         "\r\n";
}

GnssDriverConfig config_for(const std::string& path) {
  GnssDriverConfig c;
  c.serial.path = path;
  c.serial.baud = 115200;
  c.min_backoff_ns = 20'000'000;
  c.max_backoff_ns = 200'000'000;
  c.poll_timeout_ms = 20;
  return c;
}

TEST(SerialPort, ConfiguresRawAndReads) {
  Pty pty;
  SerialConfig c;
  c.path = pty.slave_path;
  c.baud = 38400;
  SerialPort port(c);
  std::string error;
  ASSERT_TRUE(port.open(error)) << error;
  termios tio{};
  ASSERT_EQ(tcgetattr(port.fd(), &tio), 0);
  EXPECT_EQ(cfgetispeed(&tio), static_cast<speed_t>(B38400));
  EXPECT_EQ(tio.c_cflag & CSIZE, static_cast<tcflag_t>(CS8));
  EXPECT_FALSE(tio.c_cflag & PARENB);
  EXPECT_FALSE(tio.c_cflag & CSTOPB);
  EXPECT_FALSE(tio.c_cflag & CRTSCTS);
  EXPECT_FALSE(tio.c_lflag & ICANON);
  EXPECT_FALSE(tio.c_lflag & ECHO);
  EXPECT_FALSE(tio.c_iflag & ICRNL);
  char buf[64];
  EXPECT_EQ(port.read(buf, sizeof buf, 10).status, SerialPort::ReadStatus::kTimeout);
  pty.write("$GP\r\n");
  const TimestampNs before = monotonic_now();
  auto r = port.read(buf, sizeof buf, 1000);
  ASSERT_EQ(r.status, SerialPort::ReadStatus::kData);
  EXPECT_EQ(std::string(buf, r.bytes), "$GP\r\n");  // CR kept: raw
  EXPECT_GE(r.rx_ns, before);
  pty.close();
  r = port.read(buf, sizeof buf, 1000);
  EXPECT_EQ(r.status, SerialPort::ReadStatus::kHangup);
}

TEST(SerialPort, OpenErrorsNameThePath) {
  SerialConfig c;
  c.path = "/nonexistent/ttyGNSS";
  SerialPort port(c);
  std::string error;
  EXPECT_FALSE(port.open(error));
  EXPECT_NE(error.find("/nonexistent/ttyGNSS"), std::string::npos);
  Pty pty;
  c.path = pty.slave_path;
  c.baud = 12345;
  SerialPort bad_baud(c);
  EXPECT_FALSE(bad_baud.open(error));
  EXPECT_NE(error.find("12345"), std::string::npos);
}

TEST(GnssDriver, PartialWritesBurstsAndGarbage) {
  Pty pty;
  Sink sink;
  GnssDriver driver(config_for(pty.slave_path), sink.callbacks());
  driver.start();
  ASSERT_TRUE(wait_until([&] { return driver.link_state() == GnssDriver::LinkState::kOpen; }));
  pty.close_slave();
  // Byte by byte.
  for (char c : gga(0)) {
    pty.write(std::string(1, c));
    std::this_thread::sleep_for(1ms);
  }
  // Garbage, then a burst of three sentences in one write.
  pty.write(std::string("\x00\xff\x13garbage$$\r\n", 14));
  pty.write(gga(1) + gga(2) + gga(3));
  ASSERT_TRUE(sink.wait([](Sink& s) { return s.fixes.size() >= 3; }));
  driver.stop();
  ASSERT_EQ(sink.fixes.size(), 4u);  // the fourth on stop (flush)
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(sink.fixes[i].utc_time_of_day_ns, (12 * 3600 + i) * 1'000'000'000LL);
    EXPECT_EQ(sink.fixes[i].mode, GnssFixMode::k3D);
  }
  ASSERT_EQ(sink.sentences.size(), 5u);
  EXPECT_EQ(sink.sentences[0].text, gga(0).substr(0, gga(0).size() - 2));
  const auto stats = driver.parser_stats();
  EXPECT_EQ(stats.decoded, 4u);
  EXPECT_EQ(stats.rejected(), 1u);
  // Receive times are monotonic host times, in order.
  for (std::size_t i = 1; i < sink.sentences.size(); ++i)
    EXPECT_GE(sink.sentences[i].rx_ns, sink.sentences[i - 1].rx_ns);
}

TEST(GnssDriver, HangUpVanishAndReturn) {
  testing::TempDir dir;
  const std::filesystem::path device = dir / "ttyGNSS";
  auto pty = std::make_unique<Pty>();
  std::filesystem::create_symlink(pty->slave_path, device);
  Sink sink;
  RecordedBackoff backoff(8);
  GnssDriver driver(config_for(device.string()), sink.callbacks(), nullptr, backoff.fn());
  driver.start();
  ASSERT_TRUE(wait_until([&] { return driver.link_state() == GnssDriver::LinkState::kOpen; }));
  pty->write(gga(0) + gga(1));
  ASSERT_TRUE(sink.wait([](Sink& s) { return s.sentences.size() >= 2; }));

  // Unplug: the path goes away, then the pty, after the driver has read a partial line.
  pty->write("$GPGGA,120002.00,4717.1");  // a partial line that never completes
  ASSERT_TRUE(wait_until([&] { return unread(*pty) == 0; }));
  std::filesystem::remove(device);
  pty.reset();
  // While absent the driver backs off: one wait after the hang-up (20 ms, the minimum),
  // then one after every failed open, doubling from 20 ms up to 200 ms. Exactly one wait
  // per attempt: no busy loop. The ninth wait holds the driver until the plug-in below.
  const std::vector<DurationNs> waits = backoff.wait_for(9);
  constexpr DurationNs ms = 1'000'000;
  EXPECT_EQ(waits, (std::vector<DurationNs>{20 * ms, 20 * ms, 40 * ms, 80 * ms, 160 * ms, 200 * ms,
                                            200 * ms, 200 * ms, 200 * ms}));
  EXPECT_EQ(driver.open_failures(), 8u);
  EXPECT_EQ(driver.link_state(), GnssDriver::LinkState::kCannotOpen);
  EXPECT_EQ(driver.hangups(), 1u);

  // Plug back in: a new pty behind the same path.
  pty = std::make_unique<Pty>();
  std::filesystem::create_symlink(pty->slave_path, device);
  backoff.release();
  ASSERT_TRUE(wait_until([&] { return driver.opens() == 2; }));
  ASSERT_TRUE(wait_until([&] { return driver.link_state() == GnssDriver::LinkState::kOpen; }));
  EXPECT_EQ(driver.open_failures(), 8u);  // the first attempt after the wait succeeded
  pty->close_slave();
  pty->write(gga(3) + gga(4));
  ASSERT_TRUE(sink.wait([](Sink& s) { return s.sentences.size() >= 4; }));
  driver.stop();
  // The partial line before the unplug was dropped, not glued to the next one.
  ASSERT_EQ(sink.sentences.size(), 4u);
  EXPECT_EQ(driver.parser_stats().rejected(), 0u);
  ASSERT_EQ(sink.fixes.size(), 4u);
  EXPECT_EQ(sink.fixes[2].utc_time_of_day_ns, (12 * 3600 + 3) * 1'000'000'000LL);
}

/// A PpsSource fed by the test.
class FakePps final : public PpsSource {
 public:
  void push(PpsEdge e) {
    std::lock_guard<std::mutex> l(m_);
    q_.push_back(e);
    cv_.notify_all();
  }
  std::optional<PpsEdge> wait(DurationNs timeout_ns) override {
    std::unique_lock<std::mutex> l(m_);
    if (!cv_.wait_for(l, std::chrono::nanoseconds(timeout_ns), [&] { return !q_.empty(); }))
      return std::nullopt;
    PpsEdge e = q_.front();
    q_.pop_front();
    return e;
  }

 private:
  std::mutex m_;
  std::condition_variable cv_;
  std::deque<PpsEdge> q_;
};

TEST(GnssDriver, PpsEdgesSetFixTimes) {
  Pty pty;
  Sink sink;
  auto fake = std::make_unique<FakePps>();
  FakePps* pps = fake.get();
  GnssDriver driver(config_for(pty.slave_path), sink.callbacks(), std::move(fake));
  driver.start();
  ASSERT_TRUE(wait_until([&] { return driver.link_state() == GnssDriver::LinkState::kOpen; }));
  pty.close_slave();
  std::vector<TimestampNs> edge_times;
  for (int s = 0; s < 3; ++s) {
    const TimestampNs t = monotonic_now();
    edge_times.push_back(t);
    pps->push(PpsEdge{t, static_cast<std::uint64_t>(s)});
    // The epoch's output comes after its pulse, and the next pulse after the output.
    ASSERT_TRUE(sink.wait([&](Sink& k) { return k.edges.size() >= edge_times.size(); }));
    pty.write(gga(s));
    ASSERT_TRUE(sink.wait([&](Sink& k) { return k.sentences.size() >= edge_times.size(); }));
  }
  ASSERT_TRUE(sink.wait([](Sink& s) { return s.fixes.size() >= 2; }));
  driver.stop();
  ASSERT_EQ(sink.fixes.size(), 3u);
  EXPECT_EQ(sink.edges.size(), 3u);
  for (int s = 0; s < 3; ++s) {
    EXPECT_EQ(sink.fixes[s].time_source, GnssTimeSource::kPps);
    EXPECT_EQ(sink.fixes[s].t_ns, edge_times[s]);  // epochs at .00: exactly the edge
    EXPECT_GT(sink.fixes[s].rx_ns, edge_times[s]);
  }
}

}  // namespace
}  // namespace geoposed::drivers
