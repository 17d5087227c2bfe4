// WriteQueue: the per-client bound, drop accounting, and that a half-written frame is
// never dropped (the stream stays framed).

#include "geoposed/service/write_queue.hpp"

#include <gtest/gtest.h>

#include <string>

namespace geoposed::service {
namespace {

Frame f(const std::string& s) { return make_frame_of(s); }

/// The unwritten bytes of the queue, front to back.
std::string pending(const WriteQueue& q) {
  iovec iov[64];
  const std::size_t n = q.gather(iov, 64);
  std::string out;
  for (std::size_t i = 0; i < n; ++i)
    out.append(static_cast<const char*>(iov[i].iov_base), iov[i].iov_len);
  return out;
}

TEST(WriteQueue, AFullQueueDropsItsOldestFrameAndCountsIt) {
  WriteQueue q;
  EXPECT_FALSE(q.push(f("a"), 3));
  EXPECT_FALSE(q.push(f("b"), 3));
  EXPECT_FALSE(q.push(f("c"), 3));
  EXPECT_TRUE(q.push(f("d"), 3));
  EXPECT_EQ(pending(q), "bcd");
  EXPECT_EQ(q.size(), 3u);
  EXPECT_EQ(q.dropped_total(), 1u);
  EXPECT_EQ(q.dropped_unreported(), 1u);
  q.mark_reported();
  EXPECT_EQ(q.dropped_unreported(), 0u);
  EXPECT_TRUE(q.push(f("e"), 3));
  EXPECT_EQ(q.dropped_total(), 2u);
  EXPECT_EQ(q.dropped_unreported(), 1u);
}

TEST(WriteQueue, AHalfWrittenFrameIsNeverDropped) {
  WriteQueue q;
  q.push(f("hello"), 2);
  q.push(f("world"), 2);
  EXPECT_EQ(q.consume(2), 0u);  // "he" written
  EXPECT_EQ(q.offset(), 2u);
  EXPECT_TRUE(q.push(f("again"), 2));  // drops "world", not the begun "hello"
  EXPECT_EQ(pending(q), "lloagain");
  EXPECT_EQ(q.consume(3), 1u);  // "llo": hello done
  EXPECT_EQ(q.offset(), 0u);
  EXPECT_EQ(pending(q), "again");
}

TEST(WriteQueue, ConsumeCompletesFramesAcrossBoundaries) {
  WriteQueue q;
  for (const char* s : {"ab", "cde", "f"}) q.push(f(s), 10);
  EXPECT_EQ(q.consume(4), 1u);  // "ab" + "cd"
  EXPECT_EQ(pending(q), "ef");
  EXPECT_EQ(q.consume(2), 2u);
  EXPECT_TRUE(q.empty());
  EXPECT_EQ(q.consume(5), 0u);  // nothing left: nothing happens
}

TEST(WriteQueue, GatherStopsAtItsLimitAndANoticeGoesFirst) {
  WriteQueue q;
  for (int i = 0; i < 5; ++i) q.push(f(std::to_string(i)), 10);
  iovec iov[2];
  EXPECT_EQ(q.gather(iov, 2), 2u);
  q.push_front(f("!"));
  EXPECT_EQ(pending(q), "!01234");
}

}  // namespace
}  // namespace geoposed::service
