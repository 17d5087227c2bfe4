#pragma once
// ReorderBuffer: puts rows that arrive almost in time order into time order, holding
// only a bounded window of them (for result files that are written as a replay goes).
//
// A row is held until it is more than `window` older than the newest row pushed: by then
// no row that is still to come can be earlier (the producer's promise: nothing arrives
// more than `window` late). Rows are written in time order, rows with equal times in
// arrival order: exactly what a stable sort of all rows by time gives. A row that breaks
// the promise (earlier than a row already written) is written at once, out of order,
// and counted in late(): never lost.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <utility>

#include "geoposed/core/time.hpp"

namespace geoposed::pipeline {

template <typename Row>
class ReorderBuffer {
 public:
  using WriteFn = std::function<void(TimestampNs, const Row&)>;

  ReorderBuffer(DurationNs window, WriteFn write) : window_(window), write_(std::move(write)) {}

  /// Adds a row at time `t`, then writes the rows that are now `window` behind.
  void push(TimestampNs t, Row row) {
    if (written_any_ && t < last_written_) {
      ++late_;
      write_(t, row);
      return;
    }
    // After every held row with time <= t: ties keep arrival order. Rows mostly come in
    // order, so the search from the back ends at once.
    auto pos = rows_.end();
    while (pos != rows_.begin() && std::prev(pos)->first > t) --pos;
    rows_.emplace(pos, t, std::move(row));
    max_size_ = std::max(max_size_, rows_.size());
    if (!any_ || t > newest_) newest_ = t;
    any_ = true;
    while (!rows_.empty() && rows_.front().first < newest_ - window_) write_front();
  }

  /// Writes every row held (end of input).
  void flush() {
    while (!rows_.empty()) write_front();
  }

  std::size_t size() const { return rows_.size(); }
  /// The most rows held at once.
  std::size_t max_size() const { return max_size_; }
  /// Rows that came later than the window allows (written out of order).
  std::uint64_t late() const { return late_; }

 private:
  void write_front() {
    last_written_ = rows_.front().first;
    written_any_ = true;
    write_(rows_.front().first, rows_.front().second);
    rows_.pop_front();
  }

  DurationNs window_;
  WriteFn write_;
  std::deque<std::pair<TimestampNs, Row>> rows_;  // sorted by time, ties in arrival order
  bool any_ = false, written_any_ = false;
  TimestampNs newest_ = 0, last_written_ = 0;
  std::size_t max_size_ = 0;
  std::uint64_t late_ = 0;
};

}  // namespace geoposed::pipeline
