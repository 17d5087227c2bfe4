#pragma once
// Protocol and Session: the contract between the transport (transport.hpp) and a
// client protocol served on one of its endpoints (pose_protocol.hpp, gpsd_protocol.hpp,
// or a test's echo protocol).
//
// The transport knows bytes, connections and frames; a protocol knows what they mean.
// For each accepted client the transport asks the endpoint's Protocol for a Session,
// attaches it to the client's Link and calls greet(); from then on it hands the session
// every chunk of bytes the client sends (any split) and asks it for the frame that
// tells the client about dropped frames. A protocol that publishes (a broadcast) keeps
// its own list of live sessions and sends through their links.
//
// Threads: everything here runs on the transport's loop thread only.
// Lifetime: a session is destroyed after on_close(), once the transport has finished
// the event or batch in which its link closed; on_close() is called exactly once.

#include <memory>
#include <string>
#include <string_view>

#include "geoposed/service/link.hpp"

namespace geoposed::service {

class Session {
 public:
  virtual ~Session() = default;
  /// The client is connected: send the protocol's greeting, if it has one.
  virtual void greet() {}
  /// Bytes the client sent. May reply, close the link, or throw: the transport then
  /// closes this client (and only it), logging the exception as the reason.
  virtual void on_input(std::string_view bytes) = 0;
  /// Whether the client uses its connection (subscribed, watching...): an active client
  /// is not closed by the idle timeout.
  virtual bool active() const = 0;
  /// The frame telling the client that `dropped` frames were lost from its queue just
  /// here (`dropped_total` so far); nullptr when the protocol has no such message.
  virtual Frame drop_notice(std::uint64_t dropped, std::uint64_t dropped_total) = 0;
  /// The link is closing (before its socket is): leave broadcast lists, update counters.
  /// The link must not be used afterwards.
  virtual void on_close() {}
};

class Protocol {
 public:
  virtual ~Protocol() = default;
  /// The session of a new client on `link` (which outlives it). No I/O here: greet().
  virtual std::unique_ptr<Session> open(Link& link) = 0;
  /// The last message to a client the server closes for `reason` (over the client
  /// limit, idle): e.g. a Goodbye frame or an ERROR line.
  virtual Frame last_words(const std::string& reason) const = 0;
  /// What makes a client active, for the idle reason: "a subscription", "?WATCH".
  virtual std::string activity() const = 0;
};

}  // namespace geoposed::service
