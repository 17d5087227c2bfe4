#pragma once
// WriteQueue: one client's bounded queue of frames waiting for its socket.
//
// Invariants: the front frame may be partly written (offset() bytes of it are sent);
// it is never dropped or reordered, so the byte stream stays framed. A push onto a full
// queue (size() >= bound) first drops the oldest frame not begun, and counts it: the
// unreported drops are told to the client (Session::drop_notice) before the next frame
// begins, exactly where the gap is. Pure: no sockets, no clock (the transport writes).

#include <sys/uio.h>

#include <cstddef>
#include <cstdint>
#include <deque>

#include "geoposed/service/link.hpp"

namespace geoposed::service {

class WriteQueue {
 public:
  /// Appends `f`; with `bound` frames queued already, drops the oldest frame not
  /// begun first. Returns whether a frame was dropped.
  bool push(Frame f, std::size_t bound);
  /// Puts `f` first (a drop notice); only when no frame is begun (offset() == 0).
  void push_front(Frame f);

  bool empty() const { return frames_.empty(); }
  std::size_t size() const { return frames_.size(); }
  /// Bytes of the front frame already written.
  std::size_t offset() const { return offset_; }

  /// Points `iov` at the unwritten bytes of up to `max` frames from the front;
  /// returns how many entries it filled.
  std::size_t gather(iovec* iov, std::size_t max) const;
  /// `n` bytes (from the front, as gathered) were written; returns the frames completed.
  std::size_t consume(std::size_t n);

  std::uint64_t dropped_total() const { return dropped_total_; }
  /// Drops not yet told to the client.
  std::uint64_t dropped_unreported() const { return dropped_unreported_; }
  void mark_reported() { dropped_unreported_ = 0; }

 private:
  std::deque<Frame> frames_;
  std::size_t offset_ = 0;
  std::uint64_t dropped_total_ = 0, dropped_unreported_ = 0;
};

}  // namespace geoposed::service
