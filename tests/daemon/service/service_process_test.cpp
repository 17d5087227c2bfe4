// The publisher as a real process (fake_publisher standing in for the pipeline),
// started through systemd-socket-activate with NOTIFY_SOCKET pointing at the test:
// READY and WATCHDOG arrive; 16 clients receive the whole stream in order and equal to
// the TUM file of what was published; a stalled client loses only its own (oldest)
// messages and is told so; a client sending garbage is dropped.

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <mutex>
#include <thread>

#include "activated_connect.hpp"
#include "child.hpp"
#include "geoposed/client.hpp"
#include "geoposed/core/tum.hpp"
#include "notify_listener.hpp"
#include "run.hpp"
#include "temp_dir.hpp"

namespace geoposed {
namespace {

constexpr int kPoses = 800;
constexpr int kClients = 16;

int unix_socket(int type, const std::filesystem::path& path, bool bind_it) {
  const int fd = ::socket(AF_UNIX, type | SOCK_CLOEXEC, 0);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::strncpy(a.sun_path, path.c_str(), sizeof a.sun_path - 1);
  const int r = bind_it ? ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a)
                        : ::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  if (r != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

struct Received {
  std::vector<v1::Envelope> poses;
  std::uint64_t dropped = 0;
  std::string error;
};

TEST(ServiceProcess, SocketActivatedNotifyingServerServesSixteenClients) {
  testing::TempDir dir;
  const auto sock = dir / "geoposed.sock";
  const auto notify_path = dir / "notify.sock";
  testing::NotifyListener notify(notify_path);
  ASSERT_TRUE(notify.ok());

  testing::Child server({"/usr/bin/systemd-socket-activate",
                         "-l",
                         sock.string(),
                         "--fdname=geoposed",
                         "-E",
                         "NOTIFY_SOCKET=" + notify_path.string(),
                         FAKE_PUBLISHER_BINARY,
                         "--count",
                         std::to_string(kPoses),
                         "--wait-clients",
                         std::to_string(kClients + 1),
                         "--notify",
                         "--queue",
                         "200",
                         "--sndbuf",
                         "4096",
                         "--linger",
                         "30",
                         "--tum",
                         (dir / "filter.tum").string()});
  // systemd-socket-activate execs the server on the first connection.
  for (int i = 0; i < 200 && !std::filesystem::exists(sock); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_TRUE(std::filesystem::exists(sock)) << server.err();

  std::vector<Client> clients;
  clients.push_back(testing::connect_when_listening(sock.string(), 10000));
  for (int i = 1; i < kClients; ++i) clients.push_back(Client::connect(sock.string(), 10000));
  EXPECT_EQ(clients[0].hello().protocol_major(), 1u);

  // A garbage client: an HTTP request is not a frame (its "length" is far too big).
  const int garbage = unix_socket(SOCK_STREAM, sock, false);
  ASSERT_GE(garbage, 0);
  const std::string http = "GET / HTTP/1.1\r\nHost: x\r\n\r\n";
  ASSERT_EQ(send(garbage, http.data(), http.size(), MSG_NOSIGNAL),
            static_cast<ssize_t>(http.size()));

  // A stalled client: subscribes, then reads nothing until the stream is over.
  const int stalled = unix_socket(SOCK_STREAM, sock, false);
  ASSERT_GE(stalled, 0);
  {
    v1::Envelope sub;
    sub.mutable_subscribe()->add_streams(v1::STREAM_POSE);
    const std::string f = proto::encode_frame(sub);
    ASSERT_EQ(send(stalled, f.data(), f.size(), MSG_NOSIGNAL), static_cast<ssize_t>(f.size()));
  }

  std::vector<Received> got(kClients);
  std::vector<std::thread> readers;
  for (int i = 0; i < kClients; ++i) {
    clients[i].subscribe({v1::STREAM_POSE});
    readers.emplace_back([&, i] {
      try {
        while (static_cast<int>(got[i].poses.size()) < kPoses) {
          auto e = clients[i].next(5000);
          if (!e) break;
          if (e->has_pose()) got[i].poses.push_back(*e);
          if (e->has_drop_notice()) got[i].dropped += e->drop_notice().dropped();
        }
      } catch (const std::exception& ex) {
        got[i].error = ex.what();
      }
    });
  }
  for (auto& t : readers) t.join();
  ASSERT_TRUE(server.wait_for("done ", 20000)) << server.err();

  // The garbage client was disconnected (EOF after the hello), with a logged reason.
  {
    timeval tv{5, 0};
    setsockopt(garbage, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    char buf[4096];
    ssize_t n;
    while ((n = recv(garbage, buf, sizeof buf, 0)) > 0) {
    }
    EXPECT_EQ(n, 0) << "the garbage client is still connected";
    ::close(garbage);
  }

  const auto expected = read_tum(dir / "filter.tum");
  ASSERT_EQ(expected.size(), static_cast<std::size_t>(kPoses));
  for (int i = 0; i < kClients; ++i) {
    SCOPED_TRACE("client " + std::to_string(i));
    EXPECT_EQ(got[i].error, "");
    EXPECT_EQ(got[i].dropped, 0u);
    ASSERT_EQ(got[i].poses.size(), static_cast<std::size_t>(kPoses));
    for (int k = 0; k < kPoses; ++k) {
      const auto& p = got[i].poses[k].pose();
      ASSERT_EQ(p.t_ns(), expected[k].t_ns) << "pose " << k;
      if (k > 0) {
        ASSERT_GT(got[i].poses[k].sequence(), got[i].poses[k - 1].sequence());
      }
      EXPECT_NEAR(p.p_w().x(), expected[k].pose.p.x(), 1e-8);
      EXPECT_NEAR(p.p_w().y(), expected[k].pose.p.y(), 1e-8);
      EXPECT_NEAR(p.p_w().z(), expected[k].pose.p.z(), 1e-8);
      const Eigen::Quaterniond q(p.q_w_frame().w(), p.q_w_frame().x(), p.q_w_frame().y(),
                                 p.q_w_frame().z());
      EXPECT_LT(q.angularDistance(expected[k].pose.q), 1e-8);
    }
  }

  // The stalled client now reads: it lost its oldest frames, was told how many, and
  // still has the newest ones, in order.
  {
    proto::FrameDecoder dec;
    std::vector<std::int64_t> t;
    std::uint64_t dropped = 0;
    timeval tv{2, 0};
    setsockopt(stalled, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    char buf[65536];
    while (t.empty() || t.back() != expected.back().t_ns) {
      const ssize_t n = recv(stalled, buf, sizeof buf, 0);
      if (n <= 0) break;
      dec.feed(buf, static_cast<std::size_t>(n));
      v1::Envelope e;
      while (dec.next(e) == proto::FrameDecoder::Result::kFrame) {
        if (e.has_pose()) t.push_back(e.pose().t_ns());
        if (e.has_drop_notice()) dropped = e.drop_notice().dropped_total();
      }
    }
    ::close(stalled);
    EXPECT_GT(dropped, 0u);
    ASSERT_FALSE(t.empty());
    EXPECT_EQ(t.back(), expected.back().t_ns);
    EXPECT_LT(t.size(), static_cast<std::size_t>(kPoses));
    EXPECT_TRUE(std::is_sorted(t.begin(), t.end()));
    // every pose it did not get was counted as dropped (other frames may be counted too)
    EXPECT_GE(t.size() + dropped, static_cast<std::size_t>(kPoses));
  }

  // geoposectl as a real client, while the server lingers.
  const auto ctl = testing::run({GEOPOSECTL_BINARY, "--socket", sock.string(), "status", "--json"});
  EXPECT_EQ(ctl.exit_code, 0) << ctl.err;
  EXPECT_NE(ctl.out.find("\"published\""), std::string::npos) << ctl.out;

  clients.clear();
  EXPECT_EQ(server.stop(SIGTERM), 0);
  EXPECT_NE(server.err().find("protocol error"), std::string::npos) << server.err();

  bool ready = false, watchdog = false, status = false;
  for (const auto& m : notify.messages()) {
    ready |= m.find("READY=1") != std::string::npos;
    watchdog |= m.find("WATCHDOG=1") != std::string::npos;
    status |= m.find("STATUS=") != std::string::npos;
  }
  EXPECT_TRUE(ready);
  EXPECT_TRUE(watchdog);
  EXPECT_TRUE(status);
}

TEST(ServiceProcess, OwnSocketHasConfiguredModeAndIsRemovedOnSigterm) {
  testing::TempDir dir;
  const auto sock = dir / "run/geoposed.sock";  // the directory does not exist yet
  testing::Child server({FAKE_PUBLISHER_BINARY, "--socket", sock.string(), "--socket-mode", "0640",
                         "--count", "0", "--linger", "30"});
  ASSERT_TRUE(server.wait_for("socket ", 10000)) << server.err();
  const auto st = std::filesystem::status(sock);
  EXPECT_EQ(st.type(), std::filesystem::file_type::socket);
  EXPECT_EQ(static_cast<unsigned>(st.permissions()) & 0777u, 0640u);
  // A second server on the same path refuses to steal it.
  const auto second =
      testing::run({FAKE_PUBLISHER_BINARY, "--socket", sock.string(), "--count", "0"});
  EXPECT_NE(second.exit_code, 0);
  EXPECT_NE(second.err.find("another server is listening"), std::string::npos) << second.err;
  EXPECT_EQ(server.stop(SIGTERM), 0);
  EXPECT_FALSE(std::filesystem::exists(std::filesystem::symlink_status(sock)));
}

TEST(ServiceProcess, GeoposectlWatchJsonPrintsTheContractFields) {
  testing::TempDir dir;
  const auto sock = dir / "geoposed.sock";
  testing::Child server({FAKE_PUBLISHER_BINARY, "--socket", sock.string(), "--count", "50",
                         "--wait-clients", "1", "--linger", "30"});
  ASSERT_TRUE(server.wait_for("socket ", 10000)) << server.err();
  const auto r = testing::run(
      {GEOPOSECTL_BINARY, "--socket", sock.string(), "watch", "--json", "--count", "3"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::vector<std::string> lines;
  std::size_t pos = 0;
  while (pos < r.out.size()) {
    const auto nl = r.out.find('\n', pos);
    lines.push_back(r.out.substr(pos, nl - pos));
    pos = nl + 1;
  }
  ASSERT_EQ(lines.size(), 3u) << r.out;
  for (const char* key : {"\"t_ns\":1000000000", "\"latitude_deg\":", "\"longitude_deg\":",
                          "\"height_m\":", "\"q_W\":[", "\"source\":\"filter\""})
    EXPECT_NE(lines[0].find(key), std::string::npos) << key << " in " << lines[0];
  server.stop(SIGTERM);
}

}  // namespace
}  // namespace geoposed
