#pragma once
// Transport: the protocol-agnostic half of the publisher. It owns the listening
// sockets (created, or taken over from systemd socket activation), one epoll loop
// thread, and every client connection with its bounded write queue; it enforces each
// endpoint's client limit and the idle timeout, and counts drops and error
// disconnects. What bytes mean is the business of each endpoint's Protocol
// (protocol.hpp): a new protocol is a new Protocol and an EndpointConfig, not a change
// here.
//
// Threads: start() starts the loop thread; everything that touches a client (sessions,
// protocols, the hooks) runs on it. wake(), the counters and the bound addresses may be
// used from any thread. The loop never blocks on a client: writes are non-blocking,
// a client whose socket is full has EPOLLOUT armed and its queue drained when it reads.
//
// Invariants: a client's queue holds at most client_queue_frames frames (WriteQueue:
// the oldest unsent is dropped, counted, and told through Session::drop_notice()); a
// client over its endpoint's limit gets its protocol's last_words() and is closed; a
// client whose session is not active() and who has sent no request for
// idle_timeout_s is closed the same way; whatever one client's input makes throw costs
// that client its connection only. stop() ends the loop: the hooks take what is left,
// clients get up to 0.5 s to take their queues, then all are closed, and the socket
// files the transport created are removed (activated sockets belong to systemd).

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "geoposed/service/protocol.hpp"
#include "geoposed/service/write_queue.hpp"

namespace geoposed::service {

/// One listening endpoint and the protocol spoken on it.
struct EndpointConfig {
  std::string name;   ///< "pose": log lines say "pose client #3"
  std::string label;  ///< "pose socket": log lines say "pose socket: /run/..."
  /// Takes the activated socket of this name (FileDescriptorName=); empty: the first
  /// activated socket no other endpoint claims by name.
  std::string activation_name;
  /// Without an activated socket: a Unix socket created at this path, or else a TCP
  /// socket on this "HOST:PORT"; both empty: this endpoint is off.
  std::string unix_path, tcp_address;
  std::string tcp_address_key = "address";  ///< names tcp_address in errors ("gpsd address")
  std::size_t max_clients = 256;
  std::string max_clients_key = "max_clients";  ///< names the limit in the refusal reason
  Protocol* protocol = nullptr;                 ///< not owned; outlives the transport
};

struct TransportConfig {
  bool socket_activation = true;  ///< take sockets from systemd (LISTEN_FDS)
  unsigned socket_mode = 0660;    ///< of the Unix sockets created
  std::string socket_group;       ///< of the Unix sockets created; empty: unchanged
  std::size_t client_queue_frames = 512;  ///< per-client bound (at least 2)
  double idle_timeout_s = 60.0;           ///< 0: never
  int client_send_buffer = 0;             ///< SO_SNDBUF of client sockets; 0: default
};

/// What the loop calls besides the sessions (all on the loop thread).
struct TransportHooks {
  using Clock = std::chrono::steady_clock;
  /// After wake(): take what was handed over.
  std::function<void()> on_wake;
  /// At each turn of the loop: do the timed work that is due; return when to be
  /// called next (time_point::max(): no need).
  std::function<Clock::time_point(Clock::time_point now)> on_timer;
  /// The loop is stopping: take what was handed over last.
  std::function<void()> on_stop;
};

class Transport {
 public:
  using Clock = std::chrono::steady_clock;

  Transport(TransportConfig config, std::vector<EndpointConfig> endpoints, TransportHooks hooks);
  ~Transport();  ///< stop()
  Transport(const Transport&) = delete;
  Transport& operator=(const Transport&) = delete;

  /// Opens (or takes over) the endpoints' sockets and starts the loop thread. Throws
  /// std::runtime_error naming the socket or address (then nothing is left open), or
  /// when no endpoint has a socket.
  void start();
  /// Ends the loop (see above) and joins it. Idempotent.
  void stop();
  /// Makes the loop call hooks.on_wake (any thread; also during and after stop()).
  void wake();

  /// A new per-client queue bound (loop thread): a longer queue sheds its excess
  /// as frames arrive.
  void set_client_queue_frames(std::size_t frames);

  /// Clients now connected to endpoint `i` (any thread).
  std::uint32_t clients(std::size_t i) const;
  std::uint64_t client_dropped() const { return client_dropped_.load(); }
  std::uint64_t error_disconnects() const { return error_disconnects_.load(); }
  /// Endpoint `i`'s bound address (a path, "127.0.0.1:40123"; empty: off or an
  /// activated socket that is not a Unix socket) and whether systemd passed it in.
  /// Set by start().
  const std::string& address(std::size_t i) const;
  bool activated(std::size_t i) const;

 private:
  struct Endpoint;
  struct Conn;

  void open_sockets();
  void close_listeners();
  void add_fd(int fd, std::uint32_t events, std::uint64_t tag);
  void run();
  void dispatch(std::uint64_t tag, std::uint32_t events);
  void accept_all(Endpoint& ep);
  void serve_client(Conn& c, std::uint32_t events);
  void on_readable(Conn& c);
  bool enqueue(Conn& c, Frame f);
  bool flush(Conn& c);
  void set_want_out(Conn& c, bool on);
  void note_request(Conn& c);
  void close_conn(Conn& c, const std::string& why, bool error);
  void close_with_reason(Conn& c, const std::string& reason);
  void close_idle_clients(Clock::time_point now);

  TransportConfig cfg_;
  std::vector<std::unique_ptr<Endpoint>> endpoints_;
  TransportHooks hooks_;
  int epfd_ = -1, evfd_ = -1;
  std::thread loop_;
  std::atomic<bool> stopping_{false};
  bool started_ = false, stopped_ = false;
  std::atomic<std::uint64_t> client_dropped_{0}, error_disconnects_{0};

  // loop-thread state
  std::unordered_map<std::uint64_t, std::unique_ptr<Conn>> conns_;  // by connection id
  std::vector<std::unique_ptr<Conn>> closed_;  // closed this turn; destroyed at its end
  std::uint64_t next_id_ = 1;
  Clock::time_point next_idle_check_ = Clock::time_point::max();
};

}  // namespace geoposed::service
