#pragma once
// FuzzLink: the client side of a protocol session in a fuzz harness, without a socket.
// It records every frame the session sends and the requests it notes, and closes like
// the transport does (once, telling the session). Shared by the gpsd and pose-protocol
// harnesses; tests/daemon/service/recording_link.hpp is the unit tests' counterpart.

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "geoposed/service/protocol.hpp"

namespace geoposed::service {

class FuzzLink final : public Link {
 public:
  explicit FuzzLink(std::string name) : name_(std::move(name)) {}

  Session* session = nullptr;  ///< told on_close() when the link closes
  std::vector<std::string> frames;
  int requests = 0;
  bool open = true, error = false;
  std::string why;

  const std::string& name() const override { return name_; }
  bool send(Frame f) override {
    if (!open) return false;
    frames.push_back(*f);
    return true;
  }
  void note_request() override { ++requests; }
  void close(const std::string& w, bool e) override {
    if (!open) return;
    open = false;
    why = w;
    error = e;
    if (session != nullptr) session->on_close();
  }
  bool is_open() const override { return open; }
  std::uint64_t frames_sent() const override { return frames.size(); }
  std::uint64_t frames_dropped() const override { return 0; }

 private:
  std::string name_;
};

}  // namespace geoposed::service
