#pragma once
// geoposed::Client: a blocking client of the geoposed pose socket (protocol
// geoposed.v1, proto/README.md). Used by geoposectl and the tests; small enough to be
// the reference for clients in other languages.
//
// Usage:
//   auto c = geoposed::Client::connect("/run/geoposed/geoposed.sock");
//   c.subscribe({geoposed::v1::STREAM_POSE});
//   while (auto env = c.next()) { if (env->has_pose()) ... }
//
// Invariant: after construction hello() holds the server's hello; next() returns
// envelopes in the order the server sent them.

#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "geoposed/proto/framing.hpp"

namespace geoposed {

/// The connection failed, the peer closed it, or sent something that is not protocol.
class ClientError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Client {
 public:
  /// Connects to the Unix stream socket and reads the server hello (waits up to
  /// `timeout_ms`). Throws ClientError naming the socket on failure (with the reason
  /// when the server refuses the connection with a Goodbye).
  static Client connect(const std::string& socket_path, int timeout_ms = 5000);

  Client(Client&& other) noexcept;
  Client& operator=(Client&& other) noexcept;
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;
  ~Client();

  const v1::ServerHello& hello() const { return hello_; }

  /// Replaces the subscription. max_rate_hz: upper bound on pose messages, 0 = all.
  void subscribe(const std::vector<v1::Stream>& streams, double max_rate_hz = 0.0);
  /// Asks the server for one Status message (it arrives through next()).
  void request_status();
  /// Sends one envelope as it is (for tests and extensions).
  void send(const v1::Envelope& envelope);

  /// The next envelope, waiting up to `timeout_ms` (negative: forever). Empty on
  /// timeout or when the server closed the connection cleanly (then closed() is true).
  /// Throws ClientError on a protocol error.
  std::optional<v1::Envelope> next(int timeout_ms = -1);

  bool closed() const { return closed_; }
  int fd() const { return fd_; }

 private:
  explicit Client(int fd) : fd_(fd) {}
  int fd_ = -1;
  bool closed_ = false;
  proto::FrameDecoder decoder_;
  v1::ServerHello hello_;
};

}  // namespace geoposed
