#pragma once
// Connecting to a socket held by systemd-socket-activate: it creates the socket file
// (bind) a moment before it listens, so a connect right after the file appears can be
// refused. Seen under load (a sanitizer build running the suite with -j2).

#include <chrono>
#include <string>
#include <thread>

#include "geoposed/client.hpp"

namespace geoposed::testing {

/// Client::connect(path, hello_timeout_ms), retried while the connection is refused, for
/// at most `wait_ms`.
inline Client connect_when_listening(const std::string& path, int hello_timeout_ms,
                                     int wait_ms = 5000) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(wait_ms);
  for (;;) {
    try {
      return Client::connect(path, hello_timeout_ms);
    } catch (const ClientError& e) {
      const bool refused = std::string(e.what()).find("Connection refused") != std::string::npos;
      if (!refused || std::chrono::steady_clock::now() > end) throw;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

}  // namespace geoposed::testing
