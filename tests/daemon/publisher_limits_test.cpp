// Publisher::set_limits (what `geoposed run` applies on SIGHUP): a new gpsd rate bound
// takes effect for the poses published after it. The bound is on pose time, so the
// TPV counts are exact; a GNSS fix (one SKY report) marks the end of each batch.

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <poll.h>
#include <cstring>
#include <string>

#include "geoposed/service/publisher.hpp"
#include "temp_dir.hpp"

namespace geoposed::service {
namespace {

class LineReader {
 public:
  explicit LineReader(int fd) : fd_(fd) {}
  /// The next line, or empty after 5 s without one.
  std::string next() {
    for (;;) {
      const auto nl = buf_.find('\n');
      if (nl != std::string::npos) {
        std::string line = buf_.substr(0, nl);
        buf_.erase(0, nl + 1);
        return line;
      }
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 5000) <= 0) return {};
      char b[4096];
      const ssize_t n = ::read(fd_, b, sizeof b);
      if (n <= 0) return {};
      buf_.append(b, static_cast<std::size_t>(n));
    }
  }

 private:
  int fd_;
  std::string buf_;
};

/// Publishes `n` body poses 10 ms apart from t0, then a fix; returns the TPVs seen.
int tpvs_for_batch(Publisher& pub, LineReader& lines, TimestampNs t0, int n) {
  for (int k = 0; k < n; ++k) {
    PoseEstimate p;
    p.t_ns = t0 + k * 10'000'000LL;
    p.initialised = true;
    pub.publish(p);
  }
  GnssFix fix;
  fix.t_ns = t0 + n * 10'000'000LL;
  pub.publish(fix);
  int tpv = 0;
  for (std::string line = lines.next(); !line.empty(); line = lines.next()) {
    if (line.find("\"class\":\"TPV\"") != std::string::npos) ++tpv;
    if (line.find("\"class\":\"SKY\"") != std::string::npos) return tpv;
  }
  ADD_FAILURE() << "no SKY report after the batch";
  return tpv;
}

TEST(PublisherLimits, NewGpsdRateAppliesToLaterPoses) {
  testing::TempDir dir;
  PublisherConfig pc;
  pc.socket_path = (dir / "p.sock").string();
  pc.gpsd_address = (dir / "gpsd.sock").string();
  pc.socket_activation = false;
  pc.gpsd_rate_hz = 10;
  Publisher pub(pc);
  pub.start();
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::strncpy(a.sun_path, pc.gpsd_address.c_str(), sizeof a.sun_path - 1);
  ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  LineReader lines(fd);
  ASSERT_NE(lines.next().find("VERSION"), std::string::npos);
  const std::string watch = "?WATCH={\"enable\":true,\"json\":true};\n";
  ASSERT_EQ(::write(fd, watch.data(), watch.size()), static_cast<ssize_t>(watch.size()));
  for (std::string line = lines.next(); line.find("\"class\":\"WATCH\"") == std::string::npos;
       line = lines.next())
    ASSERT_FALSE(line.empty()) << "no WATCH reply";
  pub.set_origin(Geodetic{47.07, 15.44, 350.0});

  EXPECT_EQ(tpvs_for_batch(pub, lines, 1'000'000'000, 100), 10);  // 1 s at 10 Hz
  pub.set_limits({50.0, 512, 1.0});
  EXPECT_EQ(tpvs_for_batch(pub, lines, 3'000'000'000, 100), 50);  // 1 s at 50 Hz
  pub.set_limits({2.0, 512, 1.0});
  EXPECT_EQ(tpvs_for_batch(pub, lines, 5'000'000'000, 100), 2);
  ::close(fd);
  pub.stop();
}

}  // namespace
}  // namespace geoposed::service
