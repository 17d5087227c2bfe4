// The Transport alone, with a trivial line protocol (EchoProtocol below) over real
// Unix sockets: what it does is independent of the pose and gpsd protocols. Echo per
// client, the client limit and its reason, the idle timeout, input that throws, a
// client that does not read (drops told where the gap is), stop(), socket files.
// Every wait is on an event (a line, EOF), bounded by a timeout.

#include "geoposed/service/transport.hpp"

#include <gtest/gtest.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "line_socket.hpp"
#include "temp_dir.hpp"

namespace geoposed::service {
namespace {

namespace fs = std::filesystem;

/// Echoes what a client sends; "sub" makes it active; "throw" throws; "quit" closes.
/// publish() (loop thread) sends a line to every client.
class EchoProtocol final : public Protocol {
 public:
  class EchoSession final : public Session {
   public:
    EchoSession(EchoProtocol& p, Link& link) : p_(p), link_(link) { p_.sessions_.push_back(this); }
    ~EchoSession() override { leave(); }
    void greet() override { link_.send(make_frame_of("hello " + link_.name() + "\n")); }
    void on_input(std::string_view bytes) override {
      const std::string s(bytes);
      link_.note_request();
      if (s.find("throw") != std::string::npos) throw std::runtime_error("asked to throw");
      if (s.find("sub") != std::string::npos) active_ = true;
      if (s.find("quit") != std::string::npos) return link_.close("asked to quit", false);
      link_.send(make_frame_of("echo " + s));
    }
    bool active() const override { return active_; }
    Frame drop_notice(std::uint64_t dropped, std::uint64_t total) override {
      return make_frame_of("dropped " + std::to_string(dropped) + " of " + std::to_string(total) +
                           "\n");
    }
    void on_close() override { leave(); }
    Link& link() { return link_; }

   private:
    void leave() {
      auto& s = p_.sessions_;
      s.erase(std::remove(s.begin(), s.end(), this), s.end());
    }
    EchoProtocol& p_;
    Link& link_;
    bool active_ = false;
  };

  std::unique_ptr<Session> open(Link& link) override {
    return std::make_unique<EchoSession>(*this, link);
  }
  Frame last_words(const std::string& reason) const override {
    return make_frame_of("bye: " + reason + "\n");
  }
  std::string activity() const override { return "sub"; }

  void publish(const Frame& f) {
    const std::vector<EchoSession*> targets = sessions_;
    for (EchoSession* s : targets) s->link().send(f);
  }

 private:
  std::vector<EchoSession*> sessions_;
};

/// A Unix-socket client read line by line.
class LineClient : public testing::LineSocket {
 public:
  explicit LineClient(const std::string& path, int rcvbuf = 0)
      : LineSocket(connect_unix(path, rcvbuf)) {}

 private:
  static int connect_unix(const std::string& path, int rcvbuf) {
    const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (rcvbuf > 0) ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::memcpy(a.sun_path, path.c_str(), path.size() + 1);
    if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0) return fd;
    ::close(fd);
    return -1;
  }
};

/// A transport with one echo endpoint at `path`; publish() hands frames to its loop.
struct EchoServer {
  EchoProtocol protocol;
  std::mutex mu;
  std::vector<Frame> pending;
  std::atomic<int> batches{0};
  Transport transport;

  EchoServer(const std::string& path, TransportConfig cfg, std::size_t max_clients = 16)
      : transport(cfg, {endpoint(path, max_clients)}, hooks()) {}

  EndpointConfig endpoint(const std::string& path, std::size_t max_clients) {
    EndpointConfig e;
    e.name = "echo";
    e.label = "echo socket";
    e.unix_path = path;
    e.max_clients = max_clients;
    e.max_clients_key = "max_echo_clients";
    e.protocol = &protocol;
    return e;
  }
  TransportHooks hooks() {
    TransportHooks h;
    h.on_wake = [this] {
      std::vector<Frame> frames;
      {
        std::lock_guard lock(mu);
        frames.swap(pending);
      }
      for (const Frame& f : frames) protocol.publish(f);
      ++batches;
    };
    h.on_stop = h.on_wake;  // what was handed over before stop() still goes out
    return h;
  }
  /// Hands `frames` to the loop as one batch.
  void publish(std::vector<Frame> frames) {
    {
      std::lock_guard lock(mu);
      pending = std::move(frames);
    }
    transport.wake();
  }
};

TransportConfig quiet_config() {
  TransportConfig c;
  c.socket_activation = false;
  return c;
}

TEST(Transport, EchoesEachClientsBytesToThatClientOnly) {
  testing::TempDir dir;
  const std::string path = (dir / "echo.sock").string();
  EchoServer server(path, quiet_config());
  server.transport.start();
  EXPECT_EQ(server.transport.address(0), path);
  EXPECT_FALSE(server.transport.activated(0));
  LineClient a(path), b(path);
  ASSERT_TRUE(a.connected() && b.connected());
  EXPECT_EQ(a.line(), "hello echo client #1");
  EXPECT_EQ(b.line(), "hello echo client #2");
  a.send("one\n");
  b.send("two\n");
  EXPECT_EQ(a.line(), "echo one");
  EXPECT_EQ(b.line(), "echo two");
  EXPECT_EQ(server.transport.clients(0), 2u);
  a.send("quit");
  EXPECT_TRUE(a.closed_by_server());
  b.send("three\n");
  EXPECT_EQ(b.line(), "echo three");
  EXPECT_EQ(server.transport.clients(0), 1u);
  EXPECT_EQ(server.transport.error_disconnects(), 0u);
}

TEST(Transport, AClientOverTheLimitIsToldWhyAndClosed) {
  testing::TempDir dir;
  const std::string path = (dir / "echo.sock").string();
  EchoServer server(path, quiet_config(), 1);
  server.transport.start();
  LineClient first(path);
  ASSERT_TRUE(first.line());
  LineClient over(path);
  EXPECT_EQ(over.line(), "bye: too many clients: 1 of 1 connected (max_echo_clients)");
  EXPECT_TRUE(over.closed_by_server());
  first.send("still here\n");
  EXPECT_EQ(first.line(), "echo still here");
  EXPECT_EQ(server.transport.clients(0), 1u);
}

TEST(Transport, IdleClientsAreClosedWithTheProtocolsReasonActiveOnesStay) {
  testing::TempDir dir;
  const std::string path = (dir / "echo.sock").string();
  TransportConfig cfg = quiet_config();
  cfg.idle_timeout_s = 0.5;
  EchoServer server(path, cfg);
  server.transport.start();
  LineClient active(path);
  ASSERT_TRUE(active.line());
  active.send("sub\n");
  ASSERT_EQ(active.line(), "echo sub");
  LineClient idle(path);
  ASSERT_TRUE(idle.line());
  EXPECT_EQ(idle.line(), "bye: idle for 0.5 s without sub (idle_timeout_s)");
  EXPECT_TRUE(idle.closed_by_server());
  active.send("ping\n");
  EXPECT_EQ(active.line(), "echo ping");
  EXPECT_EQ(server.transport.clients(0), 1u);
}

TEST(Transport, InputThatThrowsClosesOnlyThatClientAndCountsAnError) {
  testing::TempDir dir;
  const std::string path = (dir / "echo.sock").string();
  EchoServer server(path, quiet_config());
  server.transport.start();
  LineClient bad(path), good(path);
  ASSERT_TRUE(bad.line());
  ASSERT_TRUE(good.line());
  bad.send("throw\n");
  EXPECT_TRUE(bad.closed_by_server());
  EXPECT_EQ(server.transport.error_disconnects(), 1u);
  good.send("ok\n");
  EXPECT_EQ(good.line(), "echo ok");
}

TEST(Transport, AClientThatDoesNotReadLosesItsOldestFramesAndIsToldWhere) {
  testing::TempDir dir;
  const std::string path = (dir / "echo.sock").string();
  TransportConfig cfg = quiet_config();
  cfg.client_queue_frames = 8;
  cfg.client_send_buffer = 4096;
  EchoServer server(path, cfg);
  server.transport.start();
  LineClient slow(path, 4096);
  ASSERT_TRUE(slow.line());  // hello: connected and served
  constexpr int kFrames = 2000;
  std::vector<Frame> frames;
  for (int i = 0; i < kFrames; ++i)
    frames.push_back(make_frame_of(std::to_string(i) + " " + std::string(1000, 'x') + "\n"));
  server.publish(std::move(frames));  // one batch: the client reads nothing meanwhile
  std::uint64_t received = 0, dropped = 0, notices = 0;
  int last = -1;
  bool gap_pending = false;
  while (last < kFrames - 1) {
    const auto l = slow.line();
    ASSERT_TRUE(l) << "stream ended after frame " << last;
    if (l->rfind("dropped ", 0) == 0) {
      const auto of = l->find(" of ");
      const std::uint64_t n = std::stoull(l->substr(8, of - 8));
      dropped += n;
      EXPECT_EQ(std::stoull(l->substr(of + 4)), dropped) << "the notice's running total";
      ++notices;
      gap_pending = true;
      continue;
    }
    const int i = std::stoi(l->substr(0, l->find(' ')));
    EXPECT_EQ(l->size(), l->find(' ') + 1 + 1000) << "a cut frame";
    // Frames come in order; a jump is exactly where a notice said it is.
    if (i != last + 1) {
      EXPECT_TRUE(gap_pending) << "a gap before frame " << i << " without notice";
    }
    gap_pending = false;
    last = i;
    ++received;
  }
  EXPECT_GT(notices, 0u) << "nothing was dropped: the test checked nothing";
  EXPECT_EQ(received + dropped, static_cast<std::uint64_t>(kFrames));
  EXPECT_EQ(server.transport.client_dropped(), dropped);
}

TEST(Transport, StopDeliversWhatIsQueuedClosesClientsAndRemovesItsSocket) {
  testing::TempDir dir;
  const std::string path = (dir / "echo.sock").string();
  auto server = std::make_unique<EchoServer>(path, quiet_config());
  server->transport.start();
  LineClient c(path);
  ASSERT_TRUE(c.line());
  server->publish({make_frame_of("last words\n")});
  server->transport.stop();  // the batch is taken before the loop ends, or by on_stop
  EXPECT_TRUE(fs::exists(dir / "echo.sock") == false);
  EXPECT_EQ(c.line(), "last words");
  EXPECT_TRUE(c.closed_by_server());
  server->transport.stop();  // idempotent
}

TEST(Transport, AStaleSocketFileIsReplacedALiveOneIsAnError) {
  testing::TempDir dir;
  const std::string path = (dir / "echo.sock").string();
  {  // a socket file left by a killed server: bound, never unlinked
    const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::memcpy(a.sun_path, path.c_str(), path.size() + 1);
    ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    ::close(fd);
  }
  EchoServer server(path, quiet_config());
  ASSERT_NO_THROW(server.transport.start());
  EchoServer second(path, quiet_config());
  try {
    second.transport.start();
    ADD_FAILURE() << "a second server took a live socket";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("another server is listening"), std::string::npos)
        << e.what();
  }
  LineClient c(path);
  const auto hello = c.line();  // the first server still serves (#1 was the probe)
  ASSERT_TRUE(hello);
  EXPECT_EQ(hello->rfind("hello echo client #", 0), 0u) << *hello;
}

TEST(Transport, NoSocketToServeIsAnError) {
  EchoProtocol p;
  EndpointConfig off;
  off.label = "echo socket";
  off.protocol = &p;
  Transport t(quiet_config(), {off}, {});
  try {
    t.start();
    ADD_FAILURE() << "started without a socket";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "no socket to serve: no echo socket");
  }
}

}  // namespace
}  // namespace geoposed::service
