#pragma once
// Link: what a protocol session sees of its client's connection (the transport's side).
//
// The transport (transport.hpp) implements it for every connected client; tests
// implement it without a socket. A session sends whole frames of its protocol through
// it and never touches the socket: the transport owns the queue, the writes and the
// close. Invariants: send() never blocks (a full queue drops its oldest unsent frame,
// counted); once closed, a link stays closed and send() returns false, but the link
// object and its session stay valid until the transport has finished the event (or
// hand-over batch) in which it closed, so a session may close or be closed in the
// middle of its own code and simply return.

#include <cstdint>
#include <memory>
#include <string>

namespace geoposed::service {

/// One serialized message: serialized once and shared by every client queue it is in.
using Frame = std::shared_ptr<const std::string>;

class Link {
 public:
  virtual ~Link() = default;
  /// "pose client #3": the endpoint's name and the connection's number, for log lines.
  virtual const std::string& name() const = 0;
  /// Queues `f` and writes what the socket takes now. False when the link is closed
  /// (now, because the write failed, or before): the caller stops sending.
  virtual bool send(Frame f) = 0;
  /// The client made a request: its idle time starts again.
  virtual void note_request() = 0;
  /// Closes the connection; `error`: a warning naming `why` is logged and the client
  /// counts in clients_disconnected_for_errors. No-op when closed already.
  virtual void close(const std::string& why, bool error) = 0;
  virtual bool is_open() const = 0;
  /// Frames written to the socket so far.
  virtual std::uint64_t frames_sent() const = 0;
  /// Frames dropped from this client's queue so far.
  virtual std::uint64_t frames_dropped() const = 0;
};

/// A frame holding a copy of `bytes`.
inline Frame make_frame_of(std::string bytes) {
  return std::make_shared<const std::string>(std::move(bytes));
}

}  // namespace geoposed::service
