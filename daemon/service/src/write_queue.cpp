#include "geoposed/service/write_queue.hpp"

#include <utility>

namespace geoposed::service {

bool WriteQueue::push(Frame f, std::size_t bound) {
  bool dropped = false;
  if (frames_.size() >= bound) {
    const std::size_t idx = offset_ > 0 ? 1 : 0;  // never cut a half-sent frame
    if (idx < frames_.size()) {
      frames_.erase(frames_.begin() + static_cast<std::ptrdiff_t>(idx));
      ++dropped_total_;
      ++dropped_unreported_;
      dropped = true;
    }
  }
  frames_.push_back(std::move(f));
  return dropped;
}

void WriteQueue::push_front(Frame f) { frames_.push_front(std::move(f)); }

std::size_t WriteQueue::gather(iovec* iov, std::size_t max) const {
  std::size_t n = 0;
  for (std::size_t i = 0; i < frames_.size() && n < max; ++i) {
    const std::string& s = *frames_[i];
    const std::size_t skip = i == 0 ? offset_ : 0;
    iov[n].iov_base = const_cast<char*>(s.data() + skip);
    iov[n].iov_len = s.size() - skip;
    ++n;
  }
  return n;
}

std::size_t WriteQueue::consume(std::size_t n) {
  std::size_t completed = 0;
  while (n > 0 && !frames_.empty()) {
    const std::size_t rest = frames_.front()->size() - offset_;
    if (n >= rest) {
      n -= rest;
      frames_.pop_front();
      offset_ = 0;
      ++completed;
    } else {
      offset_ += n;
      n = 0;
    }
  }
  return completed;
}

}  // namespace geoposed::service
