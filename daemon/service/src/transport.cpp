#include "geoposed/service/transport.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <utility>

#include "geoposed/service/listen_sockets.hpp"

namespace geoposed::service {
namespace {

using Clock = Transport::Clock;

/// epoll tags: connections use their id (< 2^63); these are above.
constexpr std::uint64_t kWakeTag = ~std::uint64_t{0};
constexpr std::uint64_t kListenTag = std::uint64_t{1} << 63;  // | endpoint index

std::string errno_text() { return std::strerror(errno); }

[[noreturn]] void fail(const std::string& what) { throw std::runtime_error(what); }

/// `seconds` (a configuration value) as a clock duration, saturated to [0, one year].
Clock::duration duration_of_seconds(double seconds) {
  constexpr double kYear = 365.0 * 86400.0;
  const double s = std::isnan(seconds) ? 0.0 : std::clamp(seconds, 0.0, kYear);
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

/// Milliseconds from `now` until `deadline` for epoll_wait: rounded up, at most a minute.
int wait_ms(Clock::time_point now, Clock::time_point deadline) {
  if (deadline <= now) return 0;
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - now).count();
  return static_cast<int>(std::min<std::int64_t>(ms + 1, 60'000));
}

/// Reads and discards what a client sent and we will not handle, so that closing the
/// socket ends the connection with a FIN (TCP sends a reset, which may destroy the
/// reply, when unread data is left).
void discard_input(int fd) {
  char buf[4096];
  for (int round = 0; round < 16; ++round)
    if (::recv(fd, buf, sizeof buf, MSG_DONTWAIT) <= 0) return;
}

/// Tells a client that is not taken why (`last_words`), and closes it.
void refuse(int fd, const Frame& last_words) {
  // A new socket's send buffer is empty: the few bytes go in one call, or not at all.
  [[maybe_unused]] const ssize_t n =
      ::send(fd, last_words->data(), last_words->size(), MSG_NOSIGNAL | MSG_DONTWAIT);
  discard_input(fd);
  ::close(fd);
}

}  // namespace

struct Transport::Endpoint {
  EndpointConfig cfg;
  std::size_t index = 0;
  int fd = -1;
  bool owned = false;  // a Unix socket file we created (removed by stop())
  bool from_systemd = false;
  std::string address;
  std::atomic<std::uint32_t> clients{0};
};

/// One connected client: its socket, queue and session. Implements the session's Link.
struct Transport::Conn final : Link {
  Transport* t = nullptr;
  Endpoint* ep = nullptr;
  int fd = -1;
  std::uint64_t id = 0;
  std::string label;
  WriteQueue queue;
  bool want_out = false;  // EPOLLOUT armed
  bool open = true;
  std::uint64_t sent = 0;
  /// Its connection or latest request: it is idle from then on while not active().
  Clock::time_point last_request = Clock::now();
  std::unique_ptr<Session> session;

  const std::string& name() const override { return label; }
  bool send(Frame f) override { return t->enqueue(*this, std::move(f)); }
  void note_request() override { t->note_request(*this); }
  void close(const std::string& why, bool error) override { t->close_conn(*this, why, error); }
  bool is_open() const override { return open; }
  std::uint64_t frames_sent() const override { return sent; }
  std::uint64_t frames_dropped() const override { return queue.dropped_total(); }
};

Transport::Transport(TransportConfig config, std::vector<EndpointConfig> endpoints,
                     TransportHooks hooks)
    : cfg_(std::move(config)), hooks_(std::move(hooks)) {
  cfg_.client_queue_frames = std::max<std::size_t>(2, cfg_.client_queue_frames);
  for (auto& e : endpoints) {
    auto ep = std::make_unique<Endpoint>();
    ep->cfg = std::move(e);
    ep->index = endpoints_.size();
    endpoints_.push_back(std::move(ep));
  }
}

// The eventfd outlives stop(): a wake() racing with stop() may still write to it.
Transport::~Transport() {
  stop();
  if (evfd_ >= 0) ::close(evfd_);
}

std::uint32_t Transport::clients(std::size_t i) const {
  return endpoints_.at(i)->clients.load(std::memory_order_relaxed);
}
const std::string& Transport::address(std::size_t i) const { return endpoints_.at(i)->address; }
bool Transport::activated(std::size_t i) const { return endpoints_.at(i)->from_systemd; }

void Transport::set_client_queue_frames(std::size_t frames) {
  cfg_.client_queue_frames = std::max<std::size_t>(2, frames);
}

void Transport::wake() {
  const std::uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = ::write(evfd_, &one, sizeof one);
}

void Transport::open_sockets() {
  if (cfg_.socket_activation) {
    for (const ActivatedSocket& s : take_activated_sockets()) {
      Endpoint* to = nullptr;
      for (auto& ep : endpoints_)  // claimed by name
        if (!to && ep->fd < 0 && !ep->cfg.activation_name.empty() &&
            ep->cfg.activation_name == s.name)
          to = ep.get();
      for (auto& ep : endpoints_)  // else the first endpoint that takes any socket
        if (!to && ep->fd < 0 && ep->cfg.activation_name.empty()) to = ep.get();
      if (!to) {
        spdlog::warn("activated fd {} ('{}') not used", s.fd, s.name);
        continue;
      }
      to->fd = s.fd;
      to->from_systemd = true;
      to->address = unix_path_of(s.fd);
      spdlog::info("{} from systemd: {}", to->cfg.label, to->address);
    }
  }
  for (auto& ep : endpoints_) {
    if (ep->fd >= 0) continue;
    if (!ep->cfg.unix_path.empty()) {
      ep->fd = listen_unix(ep->cfg.unix_path, cfg_.socket_mode, cfg_.socket_group);
      ep->owned = true;
      ep->address = ep->cfg.unix_path;
      spdlog::info("{}: {} (mode {:o})", ep->cfg.label, ep->address, cfg_.socket_mode);
    } else if (!ep->cfg.tcp_address.empty()) {
      ep->fd = listen_tcp(ep->cfg.tcp_address, ep->address, ep->cfg.tcp_address_key);
      spdlog::info("{}: {}", ep->cfg.label, ep->address);
    }
  }
  if (std::none_of(endpoints_.begin(), endpoints_.end(), [](auto& ep) { return ep->fd >= 0; })) {
    std::string none;
    for (auto& ep : endpoints_) none += (none.empty() ? "no " : ", no ") + ep->cfg.label;
    fail("no socket to serve: " + (none.empty() ? std::string("no endpoint") : none));
  }
}

void Transport::close_listeners() {
  for (auto& ep : endpoints_) {
    if (ep->fd >= 0) ::close(ep->fd);
    ep->fd = -1;
    if (ep->owned) ::unlink(ep->address.c_str());
    ep->owned = false;
  }
}

void Transport::add_fd(int fd, std::uint32_t events, std::uint64_t tag) {
  epoll_event ev{};
  ev.events = events;
  ev.data.u64 = tag;
  if (::epoll_ctl(epfd_, EPOLL_CTL_ADD, fd, &ev) != 0) fail("epoll_ctl: " + errno_text());
}

void Transport::start() {
  if (started_) return;
  epfd_ = ::epoll_create1(EPOLL_CLOEXEC);
  if (evfd_ < 0) evfd_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  try {
    if (epfd_ < 0 || evfd_ < 0) fail("epoll/eventfd: " + errno_text());
    open_sockets();
    add_fd(evfd_, EPOLLIN, kWakeTag);
    for (auto& ep : endpoints_)
      if (ep->fd >= 0) add_fd(ep->fd, EPOLLIN, kListenTag | ep->index);
  } catch (...) {
    close_listeners();
    if (epfd_ >= 0) ::close(epfd_);
    epfd_ = -1;
    throw;
  }
  started_ = true;
  loop_ = std::thread([this] { run(); });
}

void Transport::stop() {
  if (!started_ || stopped_) return;
  stopped_ = true;
  stopping_.store(true);
  wake();
  if (loop_.joinable()) loop_.join();
  close_listeners();
  ::close(epfd_);  // (the eventfd is closed by the destructor: a racing wake() may write to it)
}

// ---------------------------------------------------------------- the loop

void Transport::run() {
  epoll_event events[64];
  while (!stopping_.load()) {
    auto now = Clock::now();
    if (now >= next_idle_check_) close_idle_clients(now);
    const Clock::time_point timer = hooks_.on_timer ? hooks_.on_timer(now) : Clock::time_point::max();
    closed_.clear();
    const int timeout_ms = wait_ms(Clock::now(), std::min(timer, next_idle_check_));
    const int n = ::epoll_wait(epfd_, events, 64, timeout_ms);
    if (n < 0 && errno != EINTR) {
      spdlog::error("epoll_wait: {}", errno_text());
      break;
    }
    for (int i = 0; i < n; ++i) dispatch(events[i].data.u64, events[i].events);
    closed_.clear();
  }
  if (hooks_.on_stop) hooks_.on_stop();
  // Deliver what is already queued, for a bounded time.
  const auto deadline = Clock::now() + std::chrono::milliseconds(500);
  while (Clock::now() < deadline) {
    bool pending = false;
    for (auto& [id, c] : conns_) pending |= !c->queue.empty();
    if (!pending) break;
    const int n = ::epoll_wait(epfd_, events, 64, 50);
    for (int i = 0; i < n; ++i)
      if ((events[i].data.u64 & kListenTag) == 0 || events[i].data.u64 == kWakeTag)
        dispatch(events[i].data.u64, events[i].events);
    closed_.clear();
  }
  while (!conns_.empty()) close_conn(*conns_.begin()->second, "server stopping", false);
  closed_.clear();
}

void Transport::dispatch(std::uint64_t tag, std::uint32_t events) {
  if (tag == kWakeTag) {
    std::uint64_t v;
    [[maybe_unused]] const ssize_t n = ::read(evfd_, &v, sizeof v);
    if (hooks_.on_wake) hooks_.on_wake();
    return;
  }
  if (tag & kListenTag) return accept_all(*endpoints_.at(tag & ~kListenTag));
  const auto it = conns_.find(tag);
  if (it == conns_.end()) return;  // closed earlier in this turn
  Conn& c = *it->second;
  // Whatever a client's input makes fail costs that client its connection, not the
  // loop (and so every other client).
  try {
    serve_client(c, events);
  } catch (const std::exception& e) {
    close_conn(c, std::string("handling its input failed: ") + e.what(), true);
  } catch (...) {
    close_conn(c, "handling its input failed: unknown exception", true);
  }
}

void Transport::accept_all(Endpoint& ep) {
  for (;;) {
    const int fd = ::accept4(ep.fd, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) {
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK) spdlog::warn("accept: {}", errno_text());
      return;
    }
    // Each endpoint has its own limit, so that one cannot lock out another.
    const std::size_t connected = ep.clients.load(std::memory_order_relaxed);
    if (connected >= ep.cfg.max_clients) {
      const std::string why = fmt::format("too many clients: {} of {} connected ({})", connected,
                                          ep.cfg.max_clients, ep.cfg.max_clients_key);
      spdlog::warn("refusing a {} client: {}", ep.cfg.name, why);
      refuse(fd, ep.cfg.protocol->last_words(why));
      continue;
    }
    if (cfg_.client_send_buffer > 0)
      ::setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &cfg_.client_send_buffer,
                   sizeof cfg_.client_send_buffer);
    auto owned = std::make_unique<Conn>();
    Conn& c = *owned;
    c.t = this;
    c.ep = &ep;
    c.fd = fd;
    c.id = next_id_++;
    c.label = fmt::format("{} client #{}", ep.cfg.name, c.id);
    conns_.emplace(c.id, std::move(owned));
    add_fd(fd, EPOLLIN, c.id);
    ep.clients.fetch_add(1, std::memory_order_relaxed);
    spdlog::debug("{} connected", c.label);
    note_request(c);  // the idle timeout runs from the connection
    c.session = ep.cfg.protocol->open(c);
    c.session->greet();
  }
}

/// One client's events: input, hang-up, room to write.
void Transport::serve_client(Conn& c, std::uint32_t events) {
  if (events & EPOLLIN) {
    on_readable(c);
    if (!c.open) return;
  } else if (events & (EPOLLERR | EPOLLHUP)) {
    close_conn(c, "hung up", false);
    return;
  }
  if (events & EPOLLOUT) flush(c);
}

void Transport::on_readable(Conn& c) {
  char buf[16384];
  for (int round = 0; round < 8; ++round) {
    const ssize_t n = ::recv(c.fd, buf, sizeof buf, MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) return;
      close_conn(c, std::string("read failed: ") + errno_text(), false);
      return;
    }
    if (n == 0) {
      close_conn(c, "closed the connection", false);
      return;
    }
    c.session->on_input(std::string_view(buf, static_cast<std::size_t>(n)));
    if (!c.open) return;
  }
}

// ---------------------------------------------------------------- writing

/// Queues a frame for `c` (dropping its oldest unsent frame when full) and writes.
/// Returns false when the client is closed.
bool Transport::enqueue(Conn& c, Frame f) {
  if (!c.open) return false;
  if (c.queue.push(std::move(f), cfg_.client_queue_frames))
    client_dropped_.fetch_add(1, std::memory_order_relaxed);
  if (c.want_out) return true;  // the socket is full; EPOLLOUT will flush
  return flush(c);
}

bool Transport::flush(Conn& c) {
  while (!c.queue.empty()) {
    if (c.queue.offset() == 0 && c.queue.dropped_unreported() > 0) {
      if (Frame notice =
              c.session->drop_notice(c.queue.dropped_unreported(), c.queue.dropped_total()))
        c.queue.push_front(std::move(notice));
      c.queue.mark_reported();
    }
    iovec iov[64];
    // After a partly sent frame with a gap behind it, send only that frame, so the
    // drop notice lands where the gap is.
    const std::size_t limit = (c.queue.offset() > 0 && c.queue.dropped_unreported() > 0) ? 1 : 64;
    msghdr msg{};
    msg.msg_iov = iov;
    msg.msg_iovlen = c.queue.gather(iov, limit);
    const ssize_t n = ::sendmsg(c.fd, &msg, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) {
        set_want_out(c, true);
        return true;
      }
      close_conn(c, std::string("write failed: ") + errno_text(), false);
      return false;
    }
    c.sent += c.queue.consume(static_cast<std::size_t>(n));
  }
  set_want_out(c, false);
  return true;
}

void Transport::set_want_out(Conn& c, bool on) {
  if (c.want_out == on) return;
  c.want_out = on;
  epoll_event ev{};
  ev.events = EPOLLIN | (on ? EPOLLOUT : 0u);
  ev.data.u64 = c.id;
  ::epoll_ctl(epfd_, EPOLL_CTL_MOD, c.fd, &ev);
}

// ---------------------------------------------------------------- closing

void Transport::close_conn(Conn& c, const std::string& why, bool error) {
  if (!c.open) return;
  c.open = false;
  if (error) {
    spdlog::warn("{}: {}; disconnected", c.label, why);
    error_disconnects_.fetch_add(1, std::memory_order_relaxed);
  } else {
    spdlog::debug("{}: {}", c.label, why);
  }
  if (c.session) c.session->on_close();
  // (counted out before the close: a client that sees EOF sees the counters without it)
  c.ep->clients.fetch_sub(1, std::memory_order_relaxed);
  ::epoll_ctl(epfd_, EPOLL_CTL_DEL, c.fd, nullptr);
  ::close(c.fd);
  const auto it = conns_.find(c.id);
  closed_.push_back(std::move(it->second));  // destroyed at the end of this turn
  conns_.erase(it);
}

/// Queues `reason` as the client's last message, sends what the socket takes now, and
/// closes it.
void Transport::close_with_reason(Conn& c, const std::string& reason) {
  if (!enqueue(c, c.ep->cfg.protocol->last_words(reason))) return;  // the write failed: closed
  discard_input(c.fd);
  close_conn(c, reason, false);
}

/// A request from `c`, or its connection: its idle time starts again.
void Transport::note_request(Conn& c) {
  c.last_request = Clock::now();
  if (cfg_.idle_timeout_s > 0)
    next_idle_check_ =
        std::min(next_idle_check_, c.last_request + duration_of_seconds(cfg_.idle_timeout_s));
}

/// Closes, with a reason, the clients that are not active() and have sent no request
/// for idle_timeout_s; schedules the next check.
void Transport::close_idle_clients(Clock::time_point now) {
  next_idle_check_ = Clock::time_point::max();
  if (!(cfg_.idle_timeout_s > 0)) return;
  const Clock::duration timeout = duration_of_seconds(cfg_.idle_timeout_s);
  std::vector<Conn*> idle;
  for (auto& [id, c] : conns_) {
    if (c->session->active()) continue;
    const Clock::time_point due = c->last_request + timeout;
    if (due <= now)
      idle.push_back(c.get());
    else
      next_idle_check_ = std::min(next_idle_check_, due);
  }
  for (Conn* c : idle)
    close_with_reason(*c, fmt::format("idle for {} s without {} (idle_timeout_s)",
                                      cfg_.idle_timeout_s, c->ep->cfg.protocol->activity()));
}

}  // namespace geoposed::service
