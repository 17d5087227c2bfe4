// Fuzz harness: what an untrusted local client sends to the service, end to end through
// a real service::Publisher (its event loop, the pose protocol's request handling and
// the gpsd endpoint's command parser), over real Unix sockets.
//
// Input layout: byte 0 chooses the endpoint (even: pose socket, odd: gpsd); the rest is
// what the client writes before it closes its side. Invariants: the server never dies
// (an uncaught exception in its loop aborts the process, which the fuzzer reports), it
// closes the connection after the client's EOF within a bound, every gpsd reply line is
// valid JSON, and it still greets the next client.
//
// Slow for a fuzz target (a connection per input: thousands per second, not millions);
// it is here for the request handling no smaller unit exposes.

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <cstring>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>
#include <string>
#include <string_view>

#include "fuzz_target.hpp"
#include "geoposed/service/publisher.hpp"

namespace fs = std::filesystem;
using geoposed::service::Publisher;
using geoposed::service::PublisherConfig;

namespace {

struct Server {
  fs::path dir;
  std::unique_ptr<Publisher> publisher;
  Server() {
    spdlog::set_level(spdlog::level::off);  // it checks behaviour; a warning per input is noise
    dir = fuzz_scratch_dir("fuzz-pub");
    PublisherConfig c;
    c.socket_path = (dir / "pose.sock").string();
    c.gpsd_address = (dir / "gpsd.sock").string();
    c.socket_activation = false;
    publisher = std::make_unique<Publisher>(c);
    publisher->start();
  }
  ~Server() {
    publisher->stop();
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

int connect_to(const std::string& path) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::memcpy(a.sun_path, path.c_str(), path.size() + 1);
  FUZZ_CHECK(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
  return fd;
}

/// Reads until the server closes (or `first_only`: until the first bytes), at most 5 s.
std::string read_reply(int fd, bool first_only) {
  std::string got;
  char buf[8192];
  for (;;) {
    pollfd p{fd, POLLIN, 0};
    FUZZ_CHECK(::poll(&p, 1, 5000) == 1);  // the server answers or closes in time
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) return got;
    got.append(buf, static_cast<std::size_t>(n));
    if (first_only) return got;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Server server;
  if (size == 0) return 0;
  const bool gpsd = data[0] & 1;
  const std::string path = gpsd ? server.publisher->gpsd_address() : server.publisher->socket_path();
  const int fd = connect_to(path);
  const char* p = reinterpret_cast<const char*>(data + 1);
  std::size_t left = size - 1;
  while (left > 0) {
    const ssize_t n = ::send(fd, p, left, MSG_NOSIGNAL);
    if (n <= 0) break;  // the server may close a broken client mid-write
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  ::shutdown(fd, SHUT_WR);
  const std::string reply = read_reply(fd, false);
  ::close(fd);
  if (gpsd) {
    std::string_view rest = reply;
    while (!rest.empty()) {
      const std::size_t end = rest.find("\r\n");
      if (end == std::string_view::npos) break;  // a line cut by the close
      FUZZ_CHECK(nlohmann::json::accept(rest.substr(0, end)));
      rest.remove_prefix(end + 2);
    }
  }
  // The server is still there: the next client is greeted.
  const int probe = connect_to(path);
  FUZZ_CHECK(!read_reply(probe, true).empty());
  ::close(probe);
  return 0;
}
