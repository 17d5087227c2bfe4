// The gpsd-compatible endpoint against gpsd's own clients (Debian gpsd-clients:
// gpspipe; python3-gps: the `gps` module): what they print must be the fused poses
// of fake_publisher's synthetic stream.

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>
#include <numbers>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "child.hpp"
#include "geoposed/core/geodesy.hpp"
#include "geoposed/service/gpsd_reports.hpp"
#include "run.hpp"
#include "synthetic_stream.hpp"
#include "temp_dir.hpp"

namespace geoposed {
namespace {

using nlohmann::json;

constexpr double kRate = 200.0;
constexpr int kPoses = 6000;  // 30 s; the server is stopped when the test is done

class GpsdEndpoint : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = std::make_unique<testing::Child>(std::vector<std::string>{
        FAKE_PUBLISHER_BINARY, "--socket", (dir_ / "geoposed.sock").string(), "--gpsd",
        "127.0.0.1:0", "--count", std::to_string(kPoses)});
    auto addr = server_->wait_for("gpsd ", 10000);
    ASSERT_TRUE(addr) << server_->err();
    addr_ = *addr;
    // index of each pose by its UTC time as gpsd prints it
    for (int i = 0; i < kPoses; ++i) {
      const auto e = testing::synthetic_pose(i, kRate);
      by_time_.emplace(service::iso8601(testing::kSyntheticUtcMinusHost + e.t_ns), i);
    }
  }
  void TearDown() override {
    if (server_) {
      EXPECT_EQ(server_->stop(SIGTERM), 0) << server_->err();
    }
  }

  std::vector<std::string> lines(const std::string& text) {
    std::vector<std::string> out;
    std::istringstream in(text);
    for (std::string l; std::getline(in, l);) {
      if (!l.empty() && l.back() == '\r') l.pop_back();
      if (!l.empty()) out.push_back(l);
    }
    return out;
  }

  testing::TempDir dir_;
  std::unique_ptr<testing::Child> server_;
  std::string addr_;
  std::map<std::string, int> by_time_;
  const EnuFrame world_{testing::kSyntheticOrigin};
};

TEST_F(GpsdEndpoint, GpspipeJsonPrintsTpvAndAttOfTheFusedPoses) {
  const auto r = testing::run({"/usr/bin/gpspipe", "-w", "-n", "16", addr_});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  int tpv = 0, att = 0;
  bool version = false;
  for (const auto& line : lines(r.out)) {
    const json j = json::parse(line);
    const std::string cls = j["class"];
    if (cls == "VERSION") {
      version = true;
      EXPECT_EQ(j["proto_major"], 3);
    }
    if (cls != "TPV" && cls != "ATT") continue;
    ASSERT_TRUE(j.contains("time")) << line;
    ASSERT_EQ(by_time_.count(j["time"]), 1u) << line;
    const int i = by_time_.at(j["time"]);
    const PoseEstimate e = testing::synthetic_pose(i, kRate);
    if (cls == "TPV") {
      ++tpv;
      const Geodetic g = world_.to_geodetic(e.p_WX);
      EXPECT_EQ(j["mode"], 3);
      EXPECT_NEAR(j["lat"].get<double>(), g.latitude_deg, 1e-9);
      EXPECT_NEAR(j["lon"].get<double>(), g.longitude_deg, 1e-9);
      EXPECT_NEAR(j["altHAE"].get<double>(), g.height_m, 1e-3);
      EXPECT_NEAR(j["altMSL"].get<double>(), g.height_m - 47.0, 1e-3);  // geoid from the fix
      EXPECT_NEAR(j["alt"].get<double>(), g.height_m - 47.0, 1e-3);
      // 95% per axis from the covariance diagonal (0.2, 0.3, 0.5 m sigma)
      EXPECT_NEAR(j["epx"].get<double>(), 1.96 * 0.2, 2e-3);
      EXPECT_NEAR(j["epy"].get<double>(), 1.96 * 0.3, 2e-3);
      EXPECT_NEAR(j["epv"].get<double>(), 1.96 * 0.5, 2e-3);
      EXPECT_NEAR(j["speed"].get<double>(), e.v_WX->head<2>().norm(), 2e-3);
    } else {
      ++att;
      const double t = i / kRate;
      const double yaw =
          0.5 * t + std::numbers::pi / 2;  // of body x in ENU, from east towards north
      double heading = std::atan2(std::cos(yaw), std::sin(yaw)) * 180 / std::numbers::pi;
      if (heading < 0) heading += 360;
      EXPECT_NEAR(j["heading"].get<double>(), heading, 2e-3) << line;
      EXPECT_NEAR(j["pitch"].get<double>(), 0.0, 2e-3);
      EXPECT_NEAR(j["roll"].get<double>(), 0.05 * std::sin(t) * 180 / std::numbers::pi, 2e-3);
    }
  }
  EXPECT_TRUE(version);
  EXPECT_GE(tpv, 4);
  EXPECT_GE(att, 4);
}

TEST_F(GpsdEndpoint, GpspipeRawPrintsValidNmeaFromTheFusedState) {
  const auto r = testing::run({"/usr/bin/gpspipe", "-r", "-n", "24", addr_});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::map<std::string, int> seen;
  for (const auto& line : lines(r.out)) {
    if (line.empty() || line[0] != '$') continue;
    const auto star = line.find('*');
    ASSERT_NE(star, std::string::npos) << line;
    unsigned char sum = 0;
    for (std::size_t k = 1; k < star; ++k) sum ^= static_cast<unsigned char>(line[k]);
    EXPECT_EQ(std::stoi(line.substr(star + 1), nullptr, 16), sum) << line;
    const std::string type = line.substr(3, 3);
    ++seen[type];
    if (type == "GGA") {
      // $GPGGA,hhmmss.ss,DDMM.MMMMMMM,N,DDDMM.MMMMMMM,E,q,...
      std::vector<std::string> f;
      std::stringstream ss(line.substr(0, star));
      for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
      ASSERT_GE(f.size(), 10u);
      const double lat = std::stod(f[2].substr(0, 2)) + std::stod(f[2].substr(2)) / 60.0;
      const double lon = std::stod(f[4].substr(0, 3)) + std::stod(f[4].substr(3)) / 60.0;
      const Eigen::Vector3d p = world_.to_enu(Geodetic{lat, lon, 0.0});
      EXPECT_NEAR(p.head<2>().norm(), 20.0, 0.01) << line;  // on the 20 m circle
      EXPECT_EQ(f[6], "2");                                 // DGPS, from the fix
      EXPECT_EQ(f[7], "12");
    }
  }
  EXPECT_GE(seen["GGA"], 2);
  EXPECT_GE(seen["RMC"], 2);
  EXPECT_GE(seen["GSA"], 2);
  EXPECT_GE(seen["GST"], 2);
}

TEST_F(GpsdEndpoint, PythonGpsModuleReadsTpv) {
  const auto colon = addr_.rfind(':');
  const std::string script =
      "import gps, sys\n"
      "s = gps.gps(host='" +
      addr_.substr(0, colon) + "', port='" + addr_.substr(colon + 1) +
      "', mode=gps.WATCH_ENABLE | gps.WATCH_JSON)\n"
      "for r in s:\n"
      "    if r['class'] == 'TPV':\n"
      "        print(r['mode'], r['lat'], r['lon'], r['time'])\n"
      "        break\n";
  testing::write_file(dir_ / "client.py", script);
  const auto r = testing::run({"/usr/bin/python3", (dir_ / "client.py").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream in(r.out);
  int mode = 0;
  double lat = 0, lon = 0;
  std::string time;
  in >> mode >> lat >> lon >> time;
  EXPECT_EQ(mode, 3);
  ASSERT_EQ(by_time_.count(time), 1u) << r.out;
  const Geodetic g = world_.to_geodetic(testing::synthetic_pose(by_time_.at(time), kRate).p_WX);
  EXPECT_NEAR(lat, g.latitude_deg, 1e-9);
  EXPECT_NEAR(lon, g.longitude_deg, 1e-9);
}

TEST_F(GpsdEndpoint, PollDevicesAndBadRequests) {
  const auto colon = addr_.rfind(':');
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(std::stoi(addr_.substr(colon + 1))));
  ::inet_pton(AF_INET, addr_.substr(0, colon).c_str(), &a.sin_addr);
  ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  timeval tv{5, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  std::string in;
  auto next_line = [&]() -> json {
    for (;;) {
      const auto nl = in.find('\n');
      if (nl != std::string::npos) {
        const std::string l = in.substr(0, nl);
        in.erase(0, nl + 1);
        return json::parse(l);
      }
      char buf[4096];
      const ssize_t n = recv(fd, buf, sizeof buf, 0);
      if (n <= 0) return json();
      in.append(buf, static_cast<std::size_t>(n));
    }
  };
  auto say = [&](const std::string& s) {
    ASSERT_EQ(send(fd, s.data(), s.size(), MSG_NOSIGNAL), static_cast<ssize_t>(s.size()));
  };
  EXPECT_EQ(next_line()["class"], "VERSION");
  say("?DEVICES;\n");
  const json d = next_line();
  EXPECT_EQ(d["class"], "DEVICES");
  EXPECT_EQ(d["devices"][0]["path"], "geoposed");
  say("?POLL;\n");
  const json p = next_line();
  EXPECT_EQ(p["class"], "POLL");
  EXPECT_EQ(p["active"], 1);
  ASSERT_EQ(p["tpv"].size(), 1u);
  EXPECT_EQ(p["tpv"][0]["class"], "TPV");
  EXPECT_EQ(p["sky"][0]["uSat"], 12);
  say("?FOO;\n");
  const json e = next_line();
  EXPECT_EQ(e["class"], "ERROR");
  say("?WATCH={not json};\n");
  EXPECT_EQ(next_line()["class"], "ERROR");
  // an endless line without a terminator gets the client disconnected, nobody else
  say("?" + std::string(20000, 'x'));
  char buf[4096];
  ssize_t n;
  while ((n = recv(fd, buf, sizeof buf, 0)) > 0) {
  }
  // closed: EOF, or a reset because our unread request was discarded; not a timeout
  EXPECT_TRUE(n == 0 || errno == ECONNRESET) << std::strerror(errno);
  ::close(fd);
  const auto again = testing::run({"/usr/bin/gpspipe", "-w", "-n", "4", addr_});
  EXPECT_EQ(again.exit_code, 0);
}

}  // namespace
}  // namespace geoposed
