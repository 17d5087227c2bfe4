#pragma once
// A connected stream socket read line by line, for tests that talk to a server the way a
// client does. How the socket is connected (Unix path, TCP address) is the caller's; this
// owns the fd and closes it. Every read waits at most 5 s, so a test never hangs.

#include <gtest/gtest.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <optional>
#include <string>

namespace geoposed::testing {

class LineSocket {
 public:
  /// Takes ownership of `fd` (-1: not connected).
  explicit LineSocket(int fd = -1) : fd_(fd) {}
  ~LineSocket() {
    if (fd_ >= 0) ::close(fd_);
  }
  LineSocket(const LineSocket&) = delete;
  LineSocket& operator=(const LineSocket&) = delete;

  bool connected() const { return fd_ >= 0; }
  void send(const std::string& bytes) {
    ASSERT_EQ(::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL),
              static_cast<ssize_t>(bytes.size()));
  }
  /// The next line without its "\n" (and a "\r" before it); empty on EOF or after 5 s
  /// without one.
  std::optional<std::string> line() {
    for (;;) {
      const auto nl = buf_.find('\n');
      if (nl != std::string::npos) {
        std::string l = buf_.substr(0, nl);
        buf_.erase(0, nl + 1);
        if (!l.empty() && l.back() == '\r') l.pop_back();
        return l;
      }
      if (!read_some()) return std::nullopt;
    }
  }
  /// Whether the server closes the connection within 5 s (what it still sends is skipped).
  bool closed_by_server() {
    while (read_some()) buf_.clear();
    return eof_;
  }

 private:
  /// One read; false on EOF, error or 5 s without data.
  bool read_some() {
    if (eof_) return false;
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, 5000) <= 0) return false;
    char b[65536];
    const ssize_t n = ::recv(fd_, b, sizeof b, 0);
    if (n <= 0) {
      eof_ = n == 0 || errno == ECONNRESET;
      return false;
    }
    buf_.append(b, static_cast<std::size_t>(n));
    return true;
  }

  int fd_ = -1;
  bool eof_ = false;
  std::string buf_;
};

}  // namespace geoposed::testing
