#pragma once
// Waiting, with a bound, until a daemon's Unix socket accepts connections.

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <thread>

namespace geoposed::testing {

/// True once a client can connect to the Unix stream socket at `path` (the probe closes
/// at once: a client that leaves), false after timeout_ms. Not the file's existence: it
/// appears at bind(), before listen(), while a connect is still refused. Not for a
/// server that counts its first clients (`replay --wait-clients`): the probe is one.
inline bool wait_for_listening(const std::filesystem::path& path, int timeout_ms) {
  const auto connects = [&] {
    const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd < 0) return false;
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, path.c_str(), sizeof addr.sun_path - 1);
    const bool ok = ::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0;
    ::close(fd);
    return ok;
  };
  for (int i = 0; i < timeout_ms / 20; ++i) {
    if (connects()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return connects();
}

}  // namespace geoposed::testing
