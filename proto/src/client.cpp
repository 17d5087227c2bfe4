#include "geoposed/client.hpp"

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace geoposed {

Client Client::connect(const std::string& socket_path, int timeout_ms) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (socket_path.size() >= sizeof addr.sun_path)
    throw ClientError(socket_path + ": socket path too long");
  std::memcpy(addr.sun_path, socket_path.c_str(), socket_path.size() + 1);
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) throw ClientError(std::string("socket: ") + std::strerror(errno));
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    const int e = errno;
    ::close(fd);
    throw ClientError(socket_path + ": cannot connect: " + std::strerror(e));
  }
  Client c(fd);
  auto first = c.next(timeout_ms);
  if (!first) throw ClientError(socket_path + ": no hello from the server");
  if (first->has_goodbye())
    throw ClientError(socket_path +
                      ": the server refused the connection: " + first->goodbye().reason());
  if (!first->has_hello()) throw ClientError(socket_path + ": first message is not a hello");
  c.hello_ = first->hello();
  if (c.hello_.protocol_major() != proto::kProtocolMajor)
    throw ClientError(socket_path + ": server speaks protocol major version " +
                      std::to_string(c.hello_.protocol_major()));
  return c;
}

Client::Client(Client&& o) noexcept
    : fd_(o.fd_), closed_(o.closed_), decoder_(std::move(o.decoder_)), hello_(std::move(o.hello_)) {
  o.fd_ = -1;
}

Client& Client::operator=(Client&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = o.fd_;
    o.fd_ = -1;
    closed_ = o.closed_;
    decoder_ = std::move(o.decoder_);
    hello_ = std::move(o.hello_);
  }
  return *this;
}

Client::~Client() {
  if (fd_ >= 0) ::close(fd_);
}

void Client::send(const v1::Envelope& envelope) {
  const std::string frame = proto::encode_frame(envelope);
  std::size_t off = 0;
  while (off < frame.size()) {
    const ssize_t n = ::send(fd_, frame.data() + off, frame.size() - off, MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw ClientError(std::string("send: ") + std::strerror(errno));
    }
    off += static_cast<std::size_t>(n);
  }
}

void Client::subscribe(const std::vector<v1::Stream>& streams, double max_rate_hz) {
  v1::Envelope e;
  auto* s = e.mutable_subscribe();
  for (auto st : streams) s->add_streams(st);
  s->set_max_rate_hz(max_rate_hz);
  send(e);
}

void Client::request_status() {
  v1::Envelope e;
  e.mutable_status_request();
  send(e);
}

std::optional<v1::Envelope> Client::next(int timeout_ms) {
  v1::Envelope env;
  for (;;) {
    switch (decoder_.next(env)) {
      case proto::FrameDecoder::Result::kFrame:
        return env;
      case proto::FrameDecoder::Result::kError:
        throw ClientError("protocol error from server: " + decoder_.error());
      case proto::FrameDecoder::Result::kNeedMore:
        break;
    }
    if (closed_) return std::nullopt;
    pollfd p{fd_, POLLIN, 0};
    const int r = ::poll(&p, 1, timeout_ms);
    if (r < 0) {
      if (errno == EINTR) continue;
      throw ClientError(std::string("poll: ") + std::strerror(errno));
    }
    if (r == 0) return std::nullopt;
    char buf[65536];
    const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
    if (n < 0) {
      if (errno == EINTR || errno == EAGAIN) continue;
      if (errno == ECONNRESET) {
        closed_ = true;
        continue;
      }
      throw ClientError(std::string("recv: ") + std::strerror(errno));
    }
    if (n == 0) {
      closed_ = true;
      if (decoder_.buffered() > 0) throw ClientError("server closed the connection mid-frame");
      continue;
    }
    decoder_.feed(buf, static_cast<std::size_t>(n));
  }
}

}  // namespace geoposed
