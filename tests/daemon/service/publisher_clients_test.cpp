// The Publisher against hostile clients (issue 16): request bytes that are not UTF-8,
// an endpoint filled with idle connections, clients that never subscribe, absurd rate
// bounds. Every wait is on an event (a line, a frame, EOF), bounded by a timeout.

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "geoposed/client.hpp"
#include "geoposed/service/publisher.hpp"
#include "geoposed/service/rate.hpp"
#include "line_socket.hpp"
#include "temp_dir.hpp"

namespace geoposed::service {
namespace {

using nlohmann::json;

/// A raw TCP connection to a gpsd endpoint "127.0.0.1:PORT", read line by line.
class GpsdConn : public testing::LineSocket {
 public:
  explicit GpsdConn(const std::string& address) : LineSocket(connect_tcp(address)) {}
  /// The next line of class `cls` (skipping others); empty on EOF or timeout.
  std::optional<json> next_of_class(const std::string& cls) {
    while (auto l = line()) {
      const json j = json::parse(*l);
      if (j.value("class", "") == cls) return j;
    }
    return std::nullopt;
  }

 private:
  static int connect_tcp(const std::string& address) {
    const auto colon = address.rfind(':');
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(std::stoi(address.substr(colon + 1))));
    ::inet_pton(AF_INET, address.substr(0, colon).c_str(), &a.sin_addr);
    const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0) return fd;
    ::close(fd);
    return -1;
  }
};

PublisherConfig config_in(const testing::TempDir& dir) {
  PublisherConfig cfg;
  cfg.socket_path = (dir / "p.sock").string();
  cfg.gpsd_address = "127.0.0.1:0";
  cfg.socket_activation = false;
  return cfg;
}

PoseEstimate pose(int i) {
  PoseEstimate e;
  e.t_ns = 1'000'000'000LL + i * 5'000'000LL;
  e.p_WX = Eigen::Vector3d(i, 0, 0);
  return e;
}

/// Reads `c` until the latched origin arrives (so its subscription is in effect).
void expect_origin(Client& c) {
  for (auto e = c.next(5000); e; e = c.next(5000))
    if (e->has_origin()) return;
  ADD_FAILURE() << "no origin after subscribing";
}

TEST(PublisherHostileInput, GpsdRequestsThatAreNotUtf8GetAValidJsonError) {
  testing::TempDir dir;
  Publisher pub(config_in(dir));
  pub.start();
  GpsdConn g(pub.gpsd_address());
  ASSERT_TRUE(g.connected());
  ASSERT_TRUE(g.line());  // VERSION
  // A cut multibyte character: "é" (C3 A9) straddles the 64-byte echo of the request.
  const std::string cut = "?" + std::string(62, 'A') + "\xc3\xa9";
  for (const std::string& request : {std::string("\xff\xfe"), std::string("?WATCH=\xff"), cut}) {
    SCOPED_TRACE(request);
    g.send(request + ";\n");
    const auto reply = g.line();
    ASSERT_TRUE(reply) << "no reply (the publisher died or closed the client)";
    json j;
    ASSERT_NO_THROW(j = json::parse(*reply)) << *reply;  // parse() rejects invalid UTF-8
    EXPECT_EQ(j["class"], "ERROR");
    EXPECT_NE(j["message"].get<std::string>().find("\xef\xbf\xbd"), std::string::npos)
        << "the invalid bytes are echoed as U+FFFD";
  }
  // The same client, another gpsd client and a pose client are all still served.
  g.send("?VERSION;\n");
  EXPECT_TRUE(g.next_of_class("VERSION"));
  GpsdConn other(pub.gpsd_address());
  ASSERT_TRUE(other.connected());
  EXPECT_TRUE(other.next_of_class("VERSION"));
  EXPECT_NO_THROW(Client::connect(pub.socket_path()));
  EXPECT_EQ(pub.stats().clients_disconnected_for_errors, 0u);
}

TEST(PublisherClientLimits, IdleGpsdClientsDoNotLockOutPoseClients) {
  testing::TempDir dir;
  PublisherConfig cfg = config_in(dir);
  cfg.max_clients = 3;
  cfg.max_gpsd_clients = 3;
  cfg.idle_timeout_s = 0;  // off: these idle clients stay
  Publisher pub(cfg);
  pub.start();
  std::vector<std::unique_ptr<GpsdConn>> idle;
  for (int i = 0; i < 3; ++i) {
    idle.push_back(std::make_unique<GpsdConn>(pub.gpsd_address()));
    ASSERT_TRUE(idle.back()->next_of_class("VERSION")) << "gpsd client " << i;
  }
  // One over the gpsd limit is told why, then closed.
  GpsdConn over(pub.gpsd_address());
  const auto refusal = over.next_of_class("ERROR");
  ASSERT_TRUE(refusal);
  EXPECT_NE((*refusal)["message"].get<std::string>().find("max_gpsd_clients"), std::string::npos)
      << *refusal;
  EXPECT_TRUE(over.closed_by_server());
  // The pose socket has its own limit.
  std::vector<Client> clients;
  for (int i = 0; i < 3; ++i) {
    ASSERT_NO_THROW(clients.push_back(Client::connect(pub.socket_path()))) << "pose client " << i;
  }
  try {
    Client::connect(pub.socket_path());
    ADD_FAILURE() << "a pose client over max_clients was served";
  } catch (const ClientError& e) {
    EXPECT_NE(std::string(e.what()).find("too many clients"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("max_clients"), std::string::npos) << e.what();
  }
  EXPECT_EQ(pub.stats().clients, 3u);
  EXPECT_EQ(pub.stats().gpsd_clients, 3u);
}

TEST(PublisherClientLimits, ClientsThatStayIdleAreClosedAfterTheTimeout) {
  testing::TempDir dir;
  PublisherConfig cfg = config_in(dir);
  cfg.idle_timeout_s = 1.0;  // the active clients subscribe well within it
  Publisher pub(cfg);
  pub.start();
  pub.set_origin({47.07, 15.44, 350.0});
  // Active clients, connected before the idle ones.
  Client subscriber = Client::connect(pub.socket_path());
  subscriber.subscribe({v1::STREAM_POSE});
  expect_origin(subscriber);
  GpsdConn watcher(pub.gpsd_address());
  ASSERT_TRUE(watcher.next_of_class("VERSION"));
  watcher.send("?WATCH={\"enable\":true,\"json\":true};\n");
  ASSERT_TRUE(watcher.next_of_class("WATCH"));
  // Idle ones.
  Client idle_pose = Client::connect(pub.socket_path());
  GpsdConn idle_gpsd(pub.gpsd_address());
  ASSERT_TRUE(idle_gpsd.next_of_class("VERSION"));

  const auto goodbye = idle_pose.next(5000);
  ASSERT_TRUE(goodbye) << "the idle pose client was not closed";
  ASSERT_TRUE(goodbye->has_goodbye());
  EXPECT_NE(goodbye->goodbye().reason().find("idle"), std::string::npos);
  EXPECT_FALSE(idle_pose.next(5000));
  EXPECT_TRUE(idle_pose.closed());
  const auto error = idle_gpsd.next_of_class("ERROR");
  ASSERT_TRUE(error) << "the idle gpsd client was not told";
  EXPECT_NE((*error)["message"].get<std::string>().find("idle"), std::string::npos);
  EXPECT_TRUE(idle_gpsd.closed_by_server());

  // Both active clients were there longer, and still get what is published.
  EXPECT_EQ(pub.stats().clients, 1u);
  EXPECT_EQ(pub.stats().gpsd_clients, 1u);
  pub.publish(pose(0));
  std::optional<v1::Envelope> e;
  do e = subscriber.next(5000);
  while (e && !e->has_pose());
  EXPECT_TRUE(e) << "the subscribed client lost its connection";
  EXPECT_TRUE(watcher.next_of_class("TPV")) << "the watching gpsd client lost its connection";
}

TEST(PublisherHostileInput, ATinyMaxRateSendsTheFirstPoseOnly) {
  testing::TempDir dir;
  Publisher pub(config_in(dir));
  pub.start();
  pub.set_origin({0, 0, 0});
  Client c = Client::connect(pub.socket_path());
  c.subscribe({v1::STREAM_POSE, v1::STREAM_GNSS}, 1e-300);  // a period of 1e309 ns
  expect_origin(c);
  for (int i = 0; i < 10; ++i) pub.publish(pose(i));
  pub.publish(GnssFix{});  // marks the end
  int poses = 0;
  for (auto e = c.next(5000); e && !e->has_gnss_fix(); e = c.next(5000)) poses += e->has_pose();
  EXPECT_EQ(poses, 1);
}

TEST(RatePeriod, SaturatesInsteadOfOverflowing) {
  constexpr auto kMax = std::numeric_limits<DurationNs>::max();
  EXPECT_EQ(period_ns_of_rate(10.0), 100'000'000);
  EXPECT_EQ(period_ns_of_rate(1e-9), 1'000'000'000'000'000'000);
  EXPECT_EQ(period_ns_of_rate(1e-10), kMax);
  EXPECT_EQ(period_ns_of_rate(1e-300), kMax);
  EXPECT_EQ(period_ns_of_rate(std::numeric_limits<double>::denorm_min()), kMax);
  EXPECT_EQ(period_ns_of_rate(0.0), 0);
  EXPECT_EQ(period_ns_of_rate(-5.0), 0);
  EXPECT_EQ(period_ns_of_rate(std::nan("")), 0);
  EXPECT_EQ(period_ns_of_rate(std::numeric_limits<double>::infinity()), 0);
}

}  // namespace
}  // namespace geoposed::service
