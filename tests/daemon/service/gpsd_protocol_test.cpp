// GpsdProtocol without sockets: each session talks to a RecordingLink. Greeting,
// ?WATCH replies and counters, ?POLL, the rate-limited fan-out by pose time, SKY to
// JSON watchers only, a too-long request, a client whose link fails mid-fan-out.

#include "geoposed/service/gpsd_protocol.hpp"

#include <algorithm>

#include <gtest/gtest.h>

#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "geoposed/service/gpsd_requests.hpp"
#include "recording_link.hpp"

namespace geoposed::service {
namespace {

using nlohmann::json;
using testing::RecordingLink;

/// A client: its link and session, attached as the transport attaches them.
struct TestClient {
  RecordingLink link;
  std::unique_ptr<Session> session;
  TestClient(GpsdProtocol& p) : session(p.open(link)) {
    link.attach(session.get());
    session->greet();
  }
  /// The lines of every frame received so far (without "\r\n"), then forgets them.
  std::vector<std::string> take_lines() {
    std::vector<std::string> out;
    for (const auto& f : link.frames) {
      std::istringstream in(f);
      for (std::string l; std::getline(in, l);) {
        EXPECT_FALSE(l.empty() || l.back() != '\r') << "a line not ended by CRLF: " << l;
        if (!l.empty() && l.back() == '\r') l.pop_back();
        out.push_back(l);
      }
    }
    link.frames.clear();
    return out;
  }
  std::vector<std::string> classes() {
    std::vector<std::string> out;
    for (const auto& l : take_lines())
      out.push_back(l.rfind('$', 0) == 0 ? l.substr(0, 6) : json::parse(l).at("class").get<std::string>());
    return out;
  }
};

FusedState state_at(TimestampNs t) {
  FusedState s;
  s.pose.t_ns = t;
  s.pose.initialised = true;
  s.origin = {47.07, 15.44, 350.0};
  s.utc_unix_ns = 1'700'000'000'000'000'000LL + t;
  return s;
}

TEST(GpsdProtocol, GreetsAndAnswersWatchWithDevicesAndTheWatchState) {
  GpsdProtocol p("1.2.3", 10.0);
  TestClient c(p);
  EXPECT_EQ(c.classes(), std::vector<std::string>{"VERSION"});
  c.session->on_input("?WATCH={\"enable\":true};");
  const auto lines = c.take_lines();
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(json::parse(lines[0])["class"], "DEVICES");
  const json w = json::parse(lines[1]);
  EXPECT_EQ(w["class"], "WATCH");
  EXPECT_EQ(w["enable"], true);
  EXPECT_EQ(w["json"], true);
  EXPECT_EQ(p.watching(), 1u);
  EXPECT_TRUE(c.session->active());
  EXPECT_EQ(c.link.requests, 1);
  c.session->on_input("?WATCH={\"enable\":false}\n?DEVICE;?VERSION;?NOPE;");
  EXPECT_EQ(c.classes(), (std::vector<std::string>{"WATCH", "DEVICE", "VERSION", "ERROR"}));
  EXPECT_EQ(p.watching(), 0u);
  EXPECT_FALSE(c.session->active());
}

TEST(GpsdProtocol, PollReportsTheLatestStateAndFix) {
  GpsdProtocol p("0", 10.0);
  TestClient c(p);
  c.take_lines();
  c.session->on_input("?POLL;");
  json poll = json::parse(c.take_lines().at(0));
  EXPECT_EQ(poll["active"], 0);
  EXPECT_TRUE(poll["tpv"].empty());
  GnssFix fix;
  fix.mode = GnssFixMode::k3D;
  p.publish(fix);
  p.publish(state_at(1'000'000'000));
  c.session->on_input("?POLL;");
  poll = json::parse(c.take_lines().at(0));
  EXPECT_EQ(poll["active"], 1);
  ASSERT_EQ(poll["tpv"].size(), 1u);
  EXPECT_EQ(poll["tpv"][0]["class"], "TPV");
  ASSERT_EQ(poll["sky"].size(), 1u);
  EXPECT_EQ(poll["sky"][0]["class"], "SKY");
  EXPECT_TRUE(poll.contains("time"));
}

TEST(GpsdProtocol, ReportsGoToWatchersOnlyAtTheRateBoundByPoseTime) {
  GpsdProtocol p("0", 10.0);
  TestClient json_client(p), nmea_client(p), geoposed_client(p), idle(p);
  json_client.session->on_input("?WATCH={\"enable\":true,\"json\":true};");
  nmea_client.session->on_input("?WATCH={\"enable\":true,\"nmea\":true};");
  geoposed_client.session->on_input("?WATCH={\"enable\":true,\"geoposed\":true};");
  for (TestClient* c : {&json_client, &nmea_client, &geoposed_client, &idle}) c->take_lines();
  for (int i = 0; i < 40; ++i) p.publish(state_at(1'000'000'000LL + i * 5'000'000LL));  // 200 Hz, 0.2 s
  std::vector<std::string> two_reports = {"TPV", "ATT", "TPV", "ATT"};
  EXPECT_EQ(json_client.classes(), two_reports);
  EXPECT_EQ(geoposed_client.classes(),
            (std::vector<std::string>{"TPV", "ATT", "GEOPOSE", "TPV", "ATT", "GEOPOSE"}));
  const auto nmea = nmea_client.classes();
  EXPECT_EQ(std::count(nmea.begin(), nmea.end(), "$GPGGA"), 2);
  EXPECT_EQ(std::count(nmea.begin(), nmea.end(), "$GPRMC"), 2);
  EXPECT_TRUE(idle.take_lines().empty());
  // A new bound applies to later poses.
  p.set_rate_hz(100.0);
  for (int i = 40; i < 80; ++i) p.publish(state_at(1'000'000'000LL + i * 5'000'000LL));
  EXPECT_EQ(json_client.classes().size(), 2u * 20u);
  // SKY goes to the JSON watchers.
  p.publish(GnssFix{});
  EXPECT_EQ(json_client.classes(), std::vector<std::string>{"SKY"});
  EXPECT_EQ(geoposed_client.classes().back(), "SKY");
  nmea_client.take_lines();
  EXPECT_TRUE(nmea_client.link.frames.empty());
  EXPECT_TRUE(idle.take_lines().empty());
}

TEST(GpsdProtocol, ARequestLineOverTheBoundClosesTheClientForAnError) {
  GpsdProtocol p("0", 10.0);
  TestClient c(p);
  c.session->on_input("?VERSION;" + std::string(kMaxGpsdRequestBytes + 1, 'x'));
  EXPECT_FALSE(c.link.is_open());
  EXPECT_TRUE(c.link.closed_for_error);
  EXPECT_EQ(c.link.closed_why, "request longer than 8192 bytes");
  EXPECT_EQ(c.classes(), (std::vector<std::string>{"VERSION", "VERSION"}));  // answered before
}

TEST(GpsdProtocol, AClientWhoseLinkFailsLeavesTheFanOutAndTheOthersAreServed) {
  GpsdProtocol p("0", 10.0);
  TestClient failing(p), good(p);
  failing.session->on_input("?WATCH={\"enable\":true};");
  good.session->on_input("?WATCH={\"enable\":true};");
  EXPECT_EQ(p.watching(), 2u);
  failing.link.fail_sends_after(static_cast<std::int64_t>(failing.link.frames.size()));
  p.publish(state_at(1'000'000'000));
  EXPECT_FALSE(failing.link.is_open());
  EXPECT_EQ(p.watching(), 1u);
  good.take_lines();
  p.publish(state_at(2'000'000'000));
  EXPECT_EQ(good.classes(), (std::vector<std::string>{"TPV", "ATT"}));
}

}  // namespace
}  // namespace geoposed::service
