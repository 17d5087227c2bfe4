#include "geoposed/service/listen_sockets.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <fmt/format.h>
#include <grp.h>
#include <netdb.h>
#include <netinet/in.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <systemd/sd-daemon.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace geoposed::service {
namespace {

std::string errno_text() { return std::strerror(errno); }

[[noreturn]] void fail(const std::string& what) { throw std::runtime_error(what); }

void set_nonblocking(int fd) {
  const int flags = fcntl(fd, F_GETFL, 0);
  fcntl(fd, F_SETFL, flags | O_NONBLOCK);
  fcntl(fd, F_SETFD, FD_CLOEXEC);
}

}  // namespace

int listen_unix(const std::string& path, unsigned mode, const std::string& group) {
  namespace fs = std::filesystem;
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof addr.sun_path) fail(path + ": bad socket path");
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  std::error_code ec;
  if (fs::exists(fs::symlink_status(path, ec))) {
    if (!fs::is_socket(fs::symlink_status(path, ec))) fail(path + ": exists and is not a socket");
    const int probe = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    const bool live = ::connect(probe, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0;
    ::close(probe);
    if (live) fail(path + ": another server is listening on this socket");
    ::unlink(path.c_str());
  }
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty() && !fs::exists(parent)) {
    fs::create_directories(parent, ec);
    if (ec) fail(parent.string() + ": cannot create the socket's directory: " + ec.message());
  }
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) fail("socket: " + errno_text());
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    const std::string e = errno_text();
    ::close(fd);
    fail(path + ": cannot bind: " + e);
  }
  if (::chmod(path.c_str(), mode) != 0)
    spdlog::warn("{}: chmod {:o}: {}", path, mode, errno_text());
  if (!group.empty()) {
    const struct group* g = ::getgrnam(group.c_str());
    if (!g) {
      ::close(fd);
      ::unlink(path.c_str());
      fail(path + ": socket group '" + group + "' does not exist");
    }
    if (::chown(path.c_str(), static_cast<uid_t>(-1), g->gr_gid) != 0)
      spdlog::warn("{}: chown to group {}: {}", path, group, errno_text());
  }
  if (::listen(fd, SOMAXCONN) != 0) {
    const std::string e = errno_text();
    ::close(fd);
    fail(path + ": listen: " + e);
  }
  return fd;
}

int listen_tcp(const std::string& address, std::string& bound, const std::string& what) {
  const std::string named = what + " '" + address + "'";
  std::string host, port;
  if (!address.empty() && address.front() == '[') {
    const auto close_br = address.find(']');
    if (close_br == std::string::npos || close_br + 1 >= address.size() ||
        address[close_br + 1] != ':')
      fail(named + ": expected [V6ADDR]:PORT");
    host = address.substr(1, close_br - 1);
    port = address.substr(close_br + 2);
  } else {
    const auto colon = address.rfind(':');
    if (colon == std::string::npos) fail(named + ": expected HOST:PORT or a /path");
    host = address.substr(0, colon);
    port = address.substr(colon + 1);
  }
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  addrinfo* res = nullptr;
  if (const int r = ::getaddrinfo(host.c_str(), port.c_str(), &hints, &res); r != 0)
    fail(named + ": " + gai_strerror(r));
  int fd = -1;
  std::string err = "no address";
  for (addrinfo* ai = res; ai; ai = ai->ai_next) {
    fd = ::socket(ai->ai_family, ai->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, ai->ai_protocol);
    if (fd < 0) continue;
    const int one = 1;
    ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (::bind(fd, ai->ai_addr, ai->ai_addrlen) == 0 && ::listen(fd, SOMAXCONN) == 0) break;
    err = errno_text();
    ::close(fd);
    fd = -1;
  }
  ::freeaddrinfo(res);
  if (fd < 0) fail(named + ": cannot listen: " + err);
  sockaddr_storage ss{};
  socklen_t len = sizeof ss;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&ss), &len);
  char buf[INET6_ADDRSTRLEN] = {};
  if (ss.ss_family == AF_INET6) {
    const auto* a = reinterpret_cast<sockaddr_in6*>(&ss);
    ::inet_ntop(AF_INET6, &a->sin6_addr, buf, sizeof buf);
    bound = fmt::format("[{}]:{}", buf, ntohs(a->sin6_port));
  } else {
    const auto* a = reinterpret_cast<sockaddr_in*>(&ss);
    ::inet_ntop(AF_INET, &a->sin_addr, buf, sizeof buf);
    bound = fmt::format("{}:{}", buf, ntohs(a->sin_port));
  }
  return fd;
}

std::string unix_path_of(int fd) {
  sockaddr_un a{};
  socklen_t len = sizeof a;
  if (::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0 || a.sun_family != AF_UNIX)
    return {};
  return std::string(a.sun_path);
}

std::vector<ActivatedSocket> take_activated_sockets() {
  std::vector<ActivatedSocket> out;
  char** names = nullptr;
  const int n = sd_listen_fds_with_names(1, &names);
  if (n < 0) spdlog::warn("sd_listen_fds: {}", std::strerror(-n));
  for (int i = 0; i < n; ++i) {
    const int fd = SD_LISTEN_FDS_START + i;
    const std::string name = names && names[i] ? names[i] : "";
    if (sd_is_socket(fd, AF_UNSPEC, SOCK_STREAM, 1) <= 0) {
      spdlog::warn("activated fd {} ('{}') is not a listening stream socket; ignored", fd, name);
      continue;
    }
    set_nonblocking(fd);
    out.push_back({fd, name});
  }
  if (names) {
    for (int i = 0; i < n; ++i) std::free(names[i]);
    std::free(names);
  }
  return out;
}

}  // namespace geoposed::service
