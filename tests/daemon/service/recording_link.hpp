#pragma once
// RecordingLink: a Link without a socket, for testing protocol sessions: it keeps every
// frame sent, the requests noted and how it was closed, and calls the attached
// session's on_close() when it closes, as the transport does.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "geoposed/service/protocol.hpp"

namespace geoposed::testing {

class RecordingLink final : public service::Link {
 public:
  void attach(service::Session* s) { session_ = s; }

  const std::string& name() const override { return name_; }
  bool send(service::Frame f) override {
    if (!open_) return false;
    if (fail_after_ >= 0 && static_cast<std::int64_t>(frames.size()) >= fail_after_) {
      close("write failed: test", false);
      return false;
    }
    frames.push_back(*f);
    return true;
  }
  void note_request() override { ++requests; }
  void close(const std::string& why, bool error) override {
    if (!open_) return;
    open_ = false;
    closed_why = why;
    closed_for_error = error;
    if (session_) session_->on_close();
  }
  bool is_open() const override { return open_; }
  std::uint64_t frames_sent() const override { return frames.size(); }
  std::uint64_t frames_dropped() const override { return dropped; }

  /// Sends after `n` frames fail (the link then closes, as a failed write does).
  void fail_sends_after(std::int64_t n) { fail_after_ = n; }

  std::vector<std::string> frames;
  int requests = 0;
  std::uint64_t dropped = 0;
  std::string closed_why;
  bool closed_for_error = false;

 private:
  std::string name_ = "test client #1";
  service::Session* session_ = nullptr;
  bool open_ = true;
  std::int64_t fail_after_ = -1;
};

/// Opens a session of `protocol` on `link` and greets, as the transport does on accept,
/// then hands it `bytes` in reads of at most `chunk` bytes while the link stays open
/// (how a client's writes arrive, cut anywhere).
inline std::unique_ptr<service::Session> open_and_feed(service::Protocol& protocol,
                                                       RecordingLink& link,
                                                       std::string_view bytes,
                                                       std::size_t chunk) {
  std::unique_ptr<service::Session> session = protocol.open(link);
  link.attach(session.get());
  session->greet();
  for (std::size_t at = 0; at < bytes.size() && link.is_open(); at += chunk)
    session->on_input(bytes.substr(at, chunk));
  return session;
}

}  // namespace geoposed::testing
