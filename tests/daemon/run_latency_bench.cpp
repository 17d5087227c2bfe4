// run_latency_bench: end-to-end latency of the live service, `geoposed run` as a real
// process on fake devices (LiveRig): from an IMU record being written into the IIO
// character device (stamped at that moment, CLOCK_MONOTONIC) to a client having
// received and decoded the fused body pose of that sample (whose t_ns is the sample's
// stamp). Covers the IIO driver thread (poll, read, decode), the bounded queue, the
// fusion thread (estimator step), the publisher hand-over and loop, and the socket.
// Prints p50 / p99 / max over all clients. Figures, not assertions: docs/BENCHMARKS.md.
//
//   run_latency_bench [--clients 16] [--seconds 10]

#include <signal.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <mutex>
#include <thread>

#include "child.hpp"
#include "geoposed/client.hpp"
#include "geoposed/core/time.hpp"
#include "live_rig.hpp"

int main(int argc, char** argv) {
  using namespace geoposed;
  CLI::App app{"geoposed run: IIO record written -> client has the fused pose"};
  int n_clients = 16;
  double seconds = 10;
  app.add_option("--clients", n_clients);
  app.add_option("--seconds", seconds);
  CLI11_PARSE(app, argc, argv);

  testing::LiveRig rig;
  std::string error;
  if (!rig.prepare(static_cast<int>(seconds) + 8, error)) {
    std::fprintf(stderr, "%s\n", error.c_str());
    return 1;
  }
  testing::write_file(rig.dir() / "geoposed.yaml", rig.config("warn"));
  testing::Child server(
      {GEOPOSED_BINARY, "run", "--config", (rig.dir() / "geoposed.yaml").string()});
  for (int i = 0; i < 250 && !std::filesystem::exists(rig.socket()); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  std::thread player([&] { rig.play(true); });

  std::mutex mu;
  std::vector<double> latencies_us;
  std::uint64_t drops = 0;
  std::vector<std::thread> clients;
  for (int c = 0; c < n_clients; ++c) {
    clients.emplace_back([&] {
      Client cl = Client::connect(rig.socket());
      cl.subscribe({v1::STREAM_POSE});
      std::vector<double> mine;
      std::uint64_t my_drops = 0;
      std::optional<std::chrono::steady_clock::time_point> tracking_since;
      while (auto e = cl.next(10000)) {
        if (e->has_drop_notice()) my_drops += e->drop_notice().dropped();
        if (!e->has_pose() || !e->pose().initialised()) continue;
        const double us = static_cast<double>(monotonic_now() - e->pose().t_ns()) * 1e-3;
        const auto now = std::chrono::steady_clock::now();
        if (!tracking_since) tracking_since = now;
        if (now - *tracking_since < std::chrono::seconds(1)) continue;  // settle
        if (now - *tracking_since > std::chrono::duration<double>(seconds + 1)) break;
        mine.push_back(us);
      }
      std::lock_guard lock(mu);
      latencies_us.insert(latencies_us.end(), mine.begin(), mine.end());
      drops += my_drops;
    });
  }
  for (auto& t : clients) t.join();
  rig.stop();
  player.join();
  const int rc = server.stop(SIGTERM);

  std::sort(latencies_us.begin(), latencies_us.end());
  auto pct = [&](double p) {
    if (latencies_us.empty()) return 0.0;
    return latencies_us[static_cast<std::size_t>(p * static_cast<double>(latencies_us.size() - 1))];
  };
  std::printf(
      "geoposed run: 200 Hz IMU, %d clients, %.0f s, %zu poses received, %llu dropped, "
      "exit %d\n",
      n_clients, seconds, latencies_us.size(), static_cast<unsigned long long>(drops), rc);
  std::printf(
      "latency IIO record written -> client decoded pose: p50 %.1f us, p99 %.1f us, "
      "max %.1f us\n",
      pct(0.5), pct(0.99), latencies_us.empty() ? 0.0 : latencies_us.back());
  return latencies_us.empty() ? 1 : 0;
}
