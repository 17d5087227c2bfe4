// The Publisher in-process: many clients, decimation, oversized messages, latched
// messages, counters, the hand-over queue's drop and back-pressure modes.

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <functional>
#include <future>
#include <iostream>
#include <thread>

#include "geoposed/client.hpp"
#include "geoposed/service/publisher.hpp"
#include "temp_dir.hpp"

namespace geoposed::service {
namespace {

PoseEstimate pose(int i) {
  PoseEstimate e;
  e.t_ns = 1'000'000'000LL + i * 5'000'000LL;
  e.p_WX = Eigen::Vector3d(i, 0, 0);
  return e;
}

/// Waits until the publisher counts `n` subscribed clients.
void wait_subscribed(const Publisher& p, std::uint32_t n) {
  for (int k = 0; k < 2000 && p.stats().subscribed < n; ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ASSERT_EQ(p.stats().subscribed, n);
}

TEST(Publisher, SixtyFourClientsEachGetEveryPoseInOrder) {
  testing::TempDir dir;
  PublisherConfig cfg;
  cfg.socket_path = (dir / "s.sock").string();
  cfg.client_queue_frames = 4096;
  Publisher pub(cfg);
  pub.start();
  constexpr int kClients = 64, kPoses = 300;
  std::vector<Client> clients;
  for (int i = 0; i < kClients; ++i) {
    clients.push_back(Client::connect(cfg.socket_path));
    clients.back().subscribe({v1::STREAM_POSE});
  }
  wait_subscribed(pub, kClients);
  pub.set_origin({10, 20, 30});
  for (int i = 0; i < kPoses; ++i) pub.publish(pose(i));
  for (auto& c : clients) {
    int n = 0;
    bool origin = false;
    while (n < kPoses) {
      auto e = c.next(5000);
      ASSERT_TRUE(e);
      ASSERT_FALSE(e->has_drop_notice());
      if (e->has_origin()) origin = true;
      if (!e->has_pose()) continue;
      ASSERT_EQ(e->pose().t_ns(), pose(n).t_ns);
      ++n;
    }
    EXPECT_TRUE(origin);
  }
  EXPECT_EQ(pub.stats().clients, static_cast<std::uint32_t>(kClients));
  EXPECT_EQ(pub.stats().client_dropped, 0u);
  pub.stop();
  EXPECT_FALSE(std::filesystem::exists(cfg.socket_path));
}

TEST(Publisher, MaxRateDecimatesPosesByTheirTime) {
  testing::TempDir dir;
  PublisherConfig cfg;
  cfg.socket_path = (dir / "s.sock").string();
  Publisher pub(cfg);
  pub.start();
  Client c = Client::connect(cfg.socket_path);
  c.subscribe({v1::STREAM_POSE}, 20.0);  // poses are 200 Hz: every 10th
  wait_subscribed(pub, 1);
  pub.set_origin({0, 0, 0});
  for (int i = 0; i < 100; ++i) pub.publish(pose(i));
  std::vector<std::int64_t> t;
  while (auto e = c.next(300))
    if (e->has_pose()) t.push_back(e->pose().t_ns());
  ASSERT_EQ(t.size(), 10u);
  for (std::size_t k = 1; k < t.size(); ++k) EXPECT_EQ(t[k] - t[k - 1], 50'000'000);
}

TEST(Publisher, OversizedClientMessageDisconnectsOnlyThatClient) {
  testing::TempDir dir;
  PublisherConfig cfg;
  cfg.socket_path = (dir / "s.sock").string();
  Publisher pub(cfg);
  pub.start();
  Client good = Client::connect(cfg.socket_path);
  good.subscribe({v1::STREAM_POSE, v1::STREAM_CALIBRATION});
  Client bad = Client::connect(cfg.socket_path);
  // a well-formed frame far above the client limit (64 KiB)
  v1::Envelope big;
  big.mutable_subscribe()->add_streams(v1::STREAM_POSE);
  big.mutable_status()->set_state(std::string(200000, 'x'));
  try {
    bad.send(big);
  } catch (const std::runtime_error&) {
    // The server may read the length, hang up, and so break our pipe mid-frame: fine.
  }
  EXPECT_FALSE(bad.next(5000));
  EXPECT_TRUE(bad.closed());
  wait_subscribed(pub, 1);
  EXPECT_EQ(pub.stats().clients_disconnected_for_errors, 1u);
  pub.set_origin({0, 0, 0});
  CameraCalibration cal;
  cal.fu = 500;
  pub.publish(cal);
  pub.publish(pose(0));
  bool got_pose = false, got_cal = false;
  while (auto e = good.next(1000)) {
    got_pose |= e->has_pose();
    got_cal |= e->has_calibration();
    if (got_pose && got_cal) break;
  }
  EXPECT_TRUE(got_pose);
  EXPECT_TRUE(got_cal);
  // a client subscribing later gets the latched calibration
  Client late = Client::connect(cfg.socket_path);
  late.subscribe({v1::STREAM_CALIBRATION});
  auto e = late.next(2000);
  ASSERT_TRUE(e);
  ASSERT_TRUE(e->has_calibration());
  EXPECT_EQ(e->calibration().fu(), 500.0);
}

TEST(Publisher, PosesBeforeTheOriginAreDroppedAndCounted) {
  testing::TempDir dir;
  PublisherConfig cfg;
  cfg.socket_path = (dir / "s.sock").string();
  Publisher pub(cfg);
  pub.start();
  Client c = Client::connect(cfg.socket_path);
  c.subscribe({v1::STREAM_POSE});
  wait_subscribed(pub, 1);
  pub.publish(pose(0));
  pub.set_origin({0, 0, 0});
  pub.publish(pose(1));
  c.request_status();
  std::vector<std::int64_t> t;
  std::uint64_t publish_dropped = 0;
  bool status = false;
  while (!status) {
    auto e = c.next(2000);
    ASSERT_TRUE(e);
    if (e->has_pose()) t.push_back(e->pose().t_ns());
    if (e->has_status()) {
      status = true;
      publish_dropped = e->status().publish_dropped();
    }
  }
  EXPECT_EQ(t, std::vector<std::int64_t>{pose(1).t_ns});
  EXPECT_EQ(publish_dropped, 1u);
}

/// Reads `c` until its next origin frame; returns that frame's sequence number.
std::uint64_t origin_sequence(Client& c) {
  for (auto e = c.next(5000); e; e = c.next(5000))
    if (e->has_origin()) return e->sequence();
  ADD_FAILURE() << "no origin";
  return 0;
}

/// What one client got of the published messages, up to the first GNSS fix.
struct Received {
  std::uint64_t messages = 0;  // numbered (published) messages received
  std::uint64_t gaps = 0;      // numbers missing between them
  std::uint64_t last = 0;      // the fix's sequence number
  bool drop_notice = false;
};

Received receive_until_fix(Client& c, std::uint64_t previous) {
  Received r;
  for (auto e = c.next(5000); e; e = c.next(5000)) {
    r.drop_notice |= e->has_drop_notice();
    if (e->sequence() == 0) continue;
    EXPECT_GT(e->sequence(), previous);
    r.gaps += e->sequence() - previous - 1;
    previous = e->sequence();
    ++r.messages;
    if (e->has_gnss_fix()) break;
  }
  r.last = previous;
  return r;
}

TEST(Publisher, HandoverDropsAreSequenceGapsCountedInStats) {
  testing::TempDir dir;
  PublisherConfig cfg;
  cfg.socket_path = (dir / "s.sock").string();
  cfg.handover_capacity = 1;         // the loop cannot keep up with a tight publish loop
  cfg.client_queue_frames = 200000;  // the client itself loses nothing
  Publisher pub(cfg);
  pub.start();
  Client c = Client::connect(cfg.socket_path);
  c.subscribe({v1::STREAM_POSE, v1::STREAM_GNSS});
  wait_subscribed(pub, 1);
  pub.set_origin({0, 0, 0});
  const std::uint64_t first = origin_sequence(c);
  ASSERT_EQ(first, 1u);
  int poses = 0;
  for (int round = 0; round < 100 && pub.stats().handover_dropped == 0; ++round)
    for (int k = 0; k < 1000; ++k) pub.publish(pose(poses++));
  ASSERT_GT(pub.stats().handover_dropped, 0u)
      << "the loop kept up with " << poses << " poses: nothing to check";
  // The newest item is never the one dropped: the fix arrives, after all that was kept.
  pub.publish(GnssFix{});
  const Received r = receive_until_fix(c, first);
  EXPECT_FALSE(r.drop_notice);
  EXPECT_EQ(r.last, static_cast<std::uint64_t>(poses) + 2);  // origin, poses, fix
  EXPECT_EQ(r.gaps, pub.stats().handover_dropped);
  EXPECT_EQ(r.messages + r.gaps, static_cast<std::uint64_t>(poses) + 1);
}

TEST(Publisher, BlockWhenFullLosesNothingFromAFastProducer) {
  testing::TempDir dir;
  PublisherConfig cfg;
  cfg.socket_path = (dir / "s.sock").string();
  cfg.handover_capacity = 4;
  cfg.block_when_full = true;
  cfg.client_queue_frames = 65536;
  Publisher pub(cfg);
  pub.start();
  Client c = Client::connect(cfg.socket_path);
  c.subscribe({v1::STREAM_POSE, v1::STREAM_GNSS});
  wait_subscribed(pub, 1);
  constexpr int kPoses = 20000;
  std::thread producer([&] {
    pub.set_origin({0, 0, 0});
    for (int i = 0; i < kPoses; ++i) pub.publish(pose(i));
    pub.publish(GnssFix{});
  });
  const std::uint64_t first = origin_sequence(c);
  const Received r = receive_until_fix(c, first);
  producer.join();
  EXPECT_EQ(first, 1u);
  EXPECT_FALSE(r.drop_notice);
  EXPECT_EQ(r.gaps, 0u);
  EXPECT_EQ(r.messages, static_cast<std::uint64_t>(kPoses) + 1);
  EXPECT_EQ(r.last, static_cast<std::uint64_t>(kPoses) + 2);
  EXPECT_EQ(pub.stats().handover_dropped, 0u);
}

/// Runs `f` on its own thread; a call that has not returned after 30 s is a deadlock,
/// which ends the test program (a blocked thread cannot be cancelled).
void returns_without_deadlock(const char* what, const std::function<void()>& f) {
  auto done = std::async(std::launch::async, f);
  if (done.wait_for(std::chrono::seconds(30)) != std::future_status::ready) {
    std::cerr << what << ": still waiting after 30 s (deadlock)\n";
    std::_Exit(1);
  }
  done.get();
}

TEST(Publisher, BlockWhenFullNeverWaitsOnceStopping) {
  testing::TempDir dir;
  PublisherConfig cfg;
  cfg.socket_path = (dir / "s.sock").string();
  cfg.handover_capacity = 1;
  cfg.block_when_full = true;
  Publisher pub(cfg);
  pub.start();
  pub.set_origin({0, 0, 0});
  // A producer waiting for room while stop() runs, and one publishing after stop():
  // the loop that would make room is gone, so waiting would never end.
  returns_without_deadlock("publish() during and after stop()", [&] {
    std::thread producer([&] {
      for (int i = 0; i < 100000; ++i) pub.publish(pose(i));
    });
    pub.stop();
    producer.join();
    for (int i = 0; i < 3; ++i) pub.publish(pose(i));
  });
  EXPECT_GT(pub.stats().published, 100000u);
}

}  // namespace
}  // namespace geoposed::service
