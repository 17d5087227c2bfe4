#pragma once
// HandoverQueue<Item>: the bounded queue from the pipeline's threads to the transport's
// loop thread (back-pressure and drop accounting). Knows nothing of what an Item is.
//
// push() is called from any thread and holds a mutex for the push only (never across
// I/O); the loop takes the whole queue at once (take_all()). A numbered item gets the
// next sequence number (1, 2, ...) as it is pushed, so an item dropped here is a gap
// in the numbers the clients see. When the queue holds `capacity` items:
//  * drop mode (live): the OLDEST item is dropped and counted; the caller is told how
//    many drops to log now (the first at once, then at most one report per 5 s with
//    the drops since; take_unreported() returns the rest);
//  * block_when_full (replay): push() waits until the loop makes room, but only while
//    the loop serves (between start_serving() and stop_serving()); otherwise it drops.
// The newest item is never the one dropped.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <utility>

namespace geoposed::service {

template <typename Item>
class HandoverQueue {
 public:
  using Clock = std::chrono::steady_clock;
  static constexpr Clock::duration kDropReportPeriod = std::chrono::seconds(5);

  struct Entry {
    Item item;
    std::uint64_t sequence = 0;  ///< 0: not numbered
  };
  struct Pushed {
    bool was_empty = false;              ///< the loop must be woken
    std::uint64_t drops_to_report = 0;   ///< drops to log now (0: none or not yet)
  };

  /// `capacity` >= 1 (a smaller value is taken as 1).
  HandoverQueue(std::size_t capacity, bool block_when_full)
      : capacity_(capacity < 1 ? 1 : capacity), block_when_full_(block_when_full) {}

  Pushed push(Item item, bool numbered) {
    Pushed r;
    std::unique_lock lock(mu_);
    if (block_when_full_)
      room_.wait(lock, [this] { return entries_.size() < capacity_ || !serving_; });
    r.was_empty = entries_.empty();
    if (entries_.size() >= capacity_) {
      entries_.pop_front();
      dropped_.fetch_add(1, std::memory_order_relaxed);
      r.drops_to_report = count_drop(Clock::now());
    }
    const std::uint64_t sequence = numbered ? ++next_sequence_ : 0;
    entries_.push_back({std::move(item), sequence});
    return r;
  }

  /// Everything queued, in order (loop thread); wakes producers waiting for room.
  std::deque<Entry> take_all() {
    std::deque<Entry> out;
    {
      std::lock_guard lock(mu_);
      out.swap(entries_);
    }
    room_.notify_all();
    return out;
  }

  /// The loop drains the queue from now on (block_when_full may wait). Returns whether
  /// items are queued already (the loop must be woken).
  bool start_serving() {
    std::lock_guard lock(mu_);
    serving_ = true;
    return !entries_.empty();
  }
  /// Ends waits in push() for good: from now on a full queue drops.
  void stop_serving() {
    {
      std::lock_guard lock(mu_);
      serving_ = false;
    }
    room_.notify_all();
  }

  /// Items dropped so far (any thread).
  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }
  /// The drops not reported by push() yet (then 0).
  std::uint64_t take_unreported() {
    std::lock_guard lock(mu_);
    return std::exchange(unreported_, 0);
  }

 private:
  std::uint64_t count_drop(Clock::time_point now) {
    ++unreported_;
    if (last_report_ && now - *last_report_ < kDropReportPeriod) return 0;
    last_report_ = now;
    return std::exchange(unreported_, 0);
  }

  const std::size_t capacity_;
  const bool block_when_full_;
  std::mutex mu_;
  std::condition_variable room_;  // room in the queue, or the loop stopped serving
  std::deque<Entry> entries_;
  std::uint64_t next_sequence_ = 0;
  bool serving_ = false;
  std::optional<Clock::time_point> last_report_;
  std::uint64_t unreported_ = 0;
  std::atomic<std::uint64_t> dropped_{0};
};

}  // namespace geoposed::service
