#pragma once
// BoundedQueue: the only way pipeline threads hand data to each other.
//
// A FIFO of at most `capacity` items, for one or more producers and consumers. Two
// ways in, chosen by the producer:
//   - push(): waits while the queue is full (back-pressure). Replay uses it, so that
//     no sample is ever lost and results do not depend on thread timing.
//   - try_push(): never waits; when full it drops the item and counts the drop. Live
//     drivers use it, so a stalled estimator can never stall a device read loop.
// close() wakes everyone: pushes fail from then on, pops drain what is left and then
// return nullopt. Invariant: size() <= capacity. blocked_pushes()/blocked_pops() count
// the threads waiting right now (an observable hook: tests wait until a thread is really
// blocked before they wake it).

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>

namespace geoposed::pipeline {

template <typename T>
class BoundedQueue {
 public:
  explicit BoundedQueue(std::size_t capacity) : capacity_(capacity == 0 ? 1 : capacity) {}
  BoundedQueue(const BoundedQueue&) = delete;
  BoundedQueue& operator=(const BoundedQueue&) = delete;

  /// Waits for room; returns false (item not queued) once the queue is closed.
  bool push(T item) {
    {
      std::unique_lock lock(mutex_);
      if (!closed_ && items_.size() >= capacity_) {
        ++blocked_pushes_;
        not_full_.wait(lock, [&] { return closed_ || items_.size() < capacity_; });
        --blocked_pushes_;
      }
      if (closed_) return false;
      items_.push_back(std::move(item));
    }
    not_empty_.notify_one();  // unlocked: the woken consumer need not wait for the lock
    return true;
  }

  /// Queues the item if there is room; otherwise drops it, counts it, returns false.
  bool try_push(T item) {
    {
      std::lock_guard lock(mutex_);
      if (closed_ || items_.size() >= capacity_) {
        ++dropped_;
        return false;
      }
      items_.push_back(std::move(item));
    }
    not_empty_.notify_one();
    return true;
  }

  /// Waits for an item; nullopt once the queue is closed and empty.
  std::optional<T> pop() {
    std::optional<T> item;
    {
      std::unique_lock lock(mutex_);
      if (!closed_ && items_.empty()) {
        ++blocked_pops_;
        not_empty_.wait(lock, [&] { return closed_ || !items_.empty(); });
        --blocked_pops_;
      }
      if (items_.empty()) return std::nullopt;
      item.emplace(std::move(items_.front()));
      items_.pop_front();
    }
    not_full_.notify_one();
    return item;
  }

  /// Waits up to `timeout` for an item. `timed_out` tells an empty wait (true) from a
  /// closed, drained queue (false); both return nullopt.
  template <typename Rep, typename Period>
  std::optional<T> pop_for(std::chrono::duration<Rep, Period> timeout, bool& timed_out) {
    std::optional<T> item;
    {
      std::unique_lock lock(mutex_);
      timed_out = !not_empty_.wait_for(lock, timeout, [&] { return closed_ || !items_.empty(); });
      if (items_.empty()) return std::nullopt;
      timed_out = false;
      item.emplace(std::move(items_.front()));
      items_.pop_front();
    }
    not_full_.notify_one();  // unlocked, as in pop()
    return item;
  }

  /// An item if one is queued now, else nullopt (never waits).
  std::optional<T> try_pop() {
    std::optional<T> item;
    {
      std::lock_guard lock(mutex_);
      if (items_.empty()) return std::nullopt;
      item.emplace(std::move(items_.front()));
      items_.pop_front();
    }
    not_full_.notify_one();
    return item;
  }

  /// No more pushes; consumers drain the rest.
  void close() {
    std::lock_guard lock(mutex_);
    closed_ = true;
    not_empty_.notify_all();
    not_full_.notify_all();
  }

  std::size_t size() const {
    std::lock_guard lock(mutex_);
    return items_.size();
  }
  std::size_t capacity() const { return capacity_; }
  std::uint64_t dropped() const {
    std::lock_guard lock(mutex_);
    return dropped_;
  }
  /// Threads waiting in push() for room / in pop() for an item, now. A thread counted
  /// here has released the lock inside the wait: only a notify (or close()) wakes it.
  std::size_t blocked_pushes() const {
    std::lock_guard lock(mutex_);
    return blocked_pushes_;
  }
  std::size_t blocked_pops() const {
    std::lock_guard lock(mutex_);
    return blocked_pops_;
  }

 private:
  const std::size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable not_empty_, not_full_;
  std::deque<T> items_;
  bool closed_ = false;
  std::uint64_t dropped_ = 0;
  std::size_t blocked_pushes_ = 0, blocked_pops_ = 0;
};

}  // namespace geoposed::pipeline
