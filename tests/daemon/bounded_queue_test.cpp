#include "geoposed/pipeline/bounded_queue.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <optional>
#include <thread>
#include <vector>

namespace geoposed::pipeline {
namespace {

TEST(BoundedQueue, FifoAndCapacity) {
  BoundedQueue<int> q(3);
  EXPECT_TRUE(q.try_push(1));
  EXPECT_TRUE(q.try_push(2));
  EXPECT_TRUE(q.try_push(3));
  EXPECT_FALSE(q.try_push(4));  // full: dropped and counted
  EXPECT_EQ(q.dropped(), 1u);
  EXPECT_EQ(q.size(), 3u);
  EXPECT_EQ(*q.pop(), 1);
  EXPECT_EQ(*q.pop(), 2);
  EXPECT_EQ(*q.try_pop(), 3);
  EXPECT_FALSE(q.try_pop());
}

TEST(BoundedQueue, PushWaitsForRoomInsteadOfDropping) {
  BoundedQueue<int> q(2);
  constexpr int kItems = 10000;
  std::thread producer([&] {
    for (int i = 0; i < kItems; ++i) ASSERT_TRUE(q.push(i));
    q.close();
  });
  int expected = 0;
  while (auto v = q.pop()) {
    EXPECT_EQ(*v, expected);
    EXPECT_LE(q.size(), 2u);
    ++expected;
  }
  producer.join();
  EXPECT_EQ(expected, kItems);
  EXPECT_EQ(q.dropped(), 0u);
}

TEST(BoundedQueue, CloseDrainsThenEnds) {
  BoundedQueue<int> q(4);
  q.push(7);
  q.push(8);
  q.close();
  EXPECT_FALSE(q.push(9));
  EXPECT_EQ(*q.pop(), 7);
  EXPECT_EQ(*q.pop(), 8);
  EXPECT_FALSE(q.pop());
}

/// Waits (bounded: 10 s) until `blocked()` counts one thread. Counted means the thread
/// has released the queue's lock inside its wait, so what follows exercises the wake-up.
template <typename F>
bool until_blocked(F blocked) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (blocked() < 1) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::yield();
  }
  return true;
}

TEST(BoundedQueue, ABlockedConsumerIsWokenByAPush) {
  BoundedQueue<int> q(2);
  std::optional<int> got;
  std::thread consumer([&] { got = q.pop(); });
  ASSERT_TRUE(until_blocked([&] { return q.blocked_pops(); }));
  EXPECT_TRUE(q.try_push(5));  // the wake-up: not_empty_ notified
  consumer.join();
  ASSERT_TRUE(got);
  EXPECT_EQ(*got, 5);
  EXPECT_EQ(q.blocked_pops(), 0u);
}

TEST(BoundedQueue, ABlockedProducerIsWokenByAPop) {
  BoundedQueue<int> q(1);
  ASSERT_TRUE(q.push(1));
  bool pushed = false;
  std::thread producer([&] { pushed = q.push(2); });
  ASSERT_TRUE(until_blocked([&] { return q.blocked_pushes(); }));
  EXPECT_EQ(q.size(), 1u);  // still waiting for room
  EXPECT_EQ(*q.pop(), 1);   // the wake-up: not_full_ notified
  producer.join();
  EXPECT_TRUE(pushed);
  EXPECT_EQ(*q.pop(), 2);
  EXPECT_EQ(q.blocked_pushes(), 0u);
  EXPECT_EQ(q.dropped(), 0u);
}

TEST(BoundedQueue, CloseWakesABlockedProducerAndConsumer) {
  BoundedQueue<int> full(1);
  full.push(1);
  std::atomic<bool> returned{false};
  std::thread producer([&] {
    EXPECT_FALSE(full.push(2));
    returned = true;
  });
  BoundedQueue<int> empty(1);
  std::thread consumer([&] { EXPECT_FALSE(empty.pop()); });
  // Both really wait (not merely started) before close() has to wake them.
  EXPECT_TRUE(until_blocked([&] { return full.blocked_pushes(); }));
  EXPECT_TRUE(until_blocked([&] { return empty.blocked_pops(); }));
  full.close();
  empty.close();
  producer.join();
  consumer.join();
  EXPECT_TRUE(returned);
  EXPECT_EQ(full.blocked_pushes(), 0u);
  EXPECT_EQ(empty.blocked_pops(), 0u);
}

TEST(BoundedQueue, ManyProducersLoseNothing) {
  BoundedQueue<int> q(8);
  constexpr int kProducers = 4, kEach = 5000;
  std::vector<std::thread> producers;
  for (int p = 0; p < kProducers; ++p)
    producers.emplace_back([&, p] {
      for (int i = 0; i < kEach; ++i) q.push(p * kEach + i);
    });
  std::vector<int> last(kProducers, -1);
  int count = 0;
  while (count < kProducers * kEach) {
    const int v = *q.pop();
    const int p = v / kEach;
    EXPECT_GT(v, last[p]);  // per-producer order is kept
    last[p] = v;
    ++count;
  }
  for (auto& t : producers) t.join();
  EXPECT_EQ(q.size(), 0u);
}

TEST(BoundedQueue, PopForTellsTimeoutFromClosed) {
  BoundedQueue<int> q(4);
  bool timed_out = false;
  EXPECT_FALSE(q.pop_for(std::chrono::milliseconds(5), timed_out));
  EXPECT_TRUE(timed_out);
  q.push(7);
  const auto v = q.pop_for(std::chrono::milliseconds(5), timed_out);
  ASSERT_TRUE(v);
  EXPECT_EQ(*v, 7);
  EXPECT_FALSE(timed_out);
  q.push(8);
  q.close();
  EXPECT_EQ(*q.pop_for(std::chrono::milliseconds(5), timed_out), 8);  // drained after close
  EXPECT_FALSE(q.pop_for(std::chrono::milliseconds(5), timed_out));
  EXPECT_FALSE(timed_out);  // closed and empty, not a timeout
}

}  // namespace
}  // namespace geoposed::pipeline
