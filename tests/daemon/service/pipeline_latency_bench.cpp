// pipeline_latency_bench: end-to-end latency of the real daemon, from an IMU sample
// entering the pipeline to a client having received and decoded the pose of that
// sample. Figures, not assertions: they go into docs/BENCHMARKS.md.
//
// It simulates a session (smoke scenario, no camera: 200 Hz IMU, 5 Hz GNSS) unless
// given one, runs
//   geoposed replay SESSION --no-slam --imu-poses --speed 1 --socket S
//            --wait-clients N --latency-trace TRACE
// and connects N clients (threads of this process) that stamp every received body
// pose with CLOCK_MONOTONIC. The daemon's trace gives, per IMU sample, when it was
// handed to the bounded queue (after pacing, where a live driver hands it over) and
// when its pose was handed to the publisher; joining on the pose time gives
//   total    = client received - sample enqueued
//   pipeline = pose handed over - sample enqueued  (queue wake-up + fusion)
//   socket   = client received - pose handed over (hand-over, publisher loop wake-up and
//              16 sends, kernel, client wake-up and decoding)
//
//   pipeline_latency_bench [--clients 16] [--duration 35] [--session DIR] [--speed 1]

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>
#include <unordered_map>

#include "child.hpp"
#include "geoposed/client.hpp"
#include "geoposed/core/time.hpp"
#include "run.hpp"
#include "temp_dir.hpp"

namespace {

struct Stats {
  std::vector<double> us;
  void add(double v) { us.push_back(v); }
  void print(const char* name) {
    std::sort(us.begin(), us.end());
    auto pct = [&](double p) {
      return us.empty() ? 0.0
                        : us[static_cast<std::size_t>(p * static_cast<double>(us.size() - 1))];
    };
    std::printf(
        "%-9s n %8zu  p50 %8.1f us  p90 %8.1f us  p99 %8.1f us  p99.9 %8.1f us  max %8.1f us\n",
        name, us.size(), pct(0.5), pct(0.9), pct(0.99), pct(0.999), us.empty() ? 0.0 : us.back());
  }
};

}  // namespace

int main(int argc, char** argv) {
  using namespace geoposed;
  CLI::App app{"end-to-end latency: IMU sample enqueued -> client received its pose"};
  int n_clients = 16;
  double duration = 35;
  std::string session, speed = "1";
  int worst = 0, rt_daemon = 0;
  app.add_option("--clients", n_clients, "clients connected before the stream starts");
  app.add_option("--duration", duration, "seconds of simulated session (without --session)");
  app.add_option("--session", session, "replay this session instead of simulating one");
  app.add_option("--speed", speed, "replay speed (1: real time, as live sensors deliver)");
  app.add_option("--worst", worst, "also list the N slowest poses (time, client, stages)");
  app.add_option("--rt-daemon", rt_daemon,
                 "run the daemon under `chrt -f PRIO` (SCHED_FIFO; needs CAP_SYS_NICE), as "
                 "systemd's CPUSchedulingPolicy=fifo would");
  CLI11_PARSE(app, argc, argv);

  testing::TempDir dir;
  if (session.empty()) {
    session = (dir / "session").string();
    const auto r = testing::run({GEOPOSED_BINARY, "simulate", "--out", session, "--scenario",
                                 "smoke", "--no-camera", "--duration", std::to_string(duration)});
    if (r.exit_code != 0) {
      std::fprintf(stderr, "simulate failed: %s\n", r.err.c_str());
      return 1;
    }
  }
  const auto sock = dir / "bench.sock";
  const auto trace_path = dir / "trace.csv";
  std::vector<std::string> cmd{GEOPOSED_BINARY,
                               "replay",
                               session,
                               "--no-slam",
                               "--imu-poses",
                               "--speed",
                               speed,
                               "--socket",
                               sock.string(),
                               "--wait-clients",
                               std::to_string(n_clients),
                               "--latency-trace",
                               trace_path.string()};
  if (rt_daemon > 0) cmd.insert(cmd.begin(), {"/usr/bin/chrt", "-f", std::to_string(rt_daemon)});
  testing::Child server(cmd);
  for (int i = 0; i < 2000 && !std::filesystem::exists(sock); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (!std::filesystem::exists(sock)) {
    std::fprintf(stderr, "the replay did not open its socket: %s\n", server.err().c_str());
    return 1;
  }

  // Per client: (pose time, received at).
  std::vector<std::vector<std::pair<TimestampNs, TimestampNs>>> received(n_clients);
  std::atomic<std::uint64_t> dropped{0};
  std::vector<std::thread> clients;
  for (int c = 0; c < n_clients; ++c) {
    clients.emplace_back([&, c] {
      try {
        Client cl = Client::connect(sock.string(), 20000);
        cl.subscribe({v1::STREAM_POSE});
        auto& mine = received[c];
        mine.reserve(static_cast<std::size_t>(duration * 250));
        while (auto e = cl.next(-1)) {
          const TimestampNs now = monotonic_now();
          if (e->has_pose()) mine.emplace_back(e->pose().t_ns(), now);
          if (e->has_drop_notice()) dropped += e->drop_notice().dropped();
        }
      } catch (const std::exception& ex) {
        std::fprintf(stderr, "client %d: %s\n", c, ex.what());
      }
    });
  }
  for (auto& t : clients) t.join();  // the replay closes them when it is done
  const int rc = server.wait_exit(60000);
  if (rc != 0) {
    std::fprintf(stderr, "replay exited with %d: %s\n", rc, server.err().c_str());
    return 1;
  }

  std::unordered_map<TimestampNs, std::pair<TimestampNs, TimestampNs>> trace;
  std::size_t imu_samples = 0;
  {
    std::ifstream in(trace_path);
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
      ++imu_samples;
      std::istringstream ss(line);
      std::string t, enq, pub;
      std::getline(ss, t, ',');
      std::getline(ss, enq, ',');
      std::getline(ss, pub, ',');
      if (pub.empty()) continue;  // before the filter was initialised
      trace.emplace(std::stoll(t), std::make_pair(std::stoll(enq), std::stoll(pub)));
    }
  }
  Stats total, pipeline, socket;
  for (const auto& [t, when] : trace) pipeline.add((when.second - when.first) * 1e-3);
  std::size_t unmatched = 0;
  struct Slow {
    double total_us, pipeline_us;
    TimestampNs t;
    int client;
  };
  std::vector<Slow> slow;
  const TimestampNs t0 = trace.empty() ? 0 : std::min_element(trace.begin(), trace.end())->first;
  for (int c = 0; c < n_clients; ++c)
    for (const auto& [t, now] : received[c]) {
      const auto it = trace.find(t);
      if (it == trace.end()) {
        ++unmatched;
        continue;
      }
      total.add((now - it->second.first) * 1e-3);
      socket.add((now - it->second.second) * 1e-3);
      if (worst > 0)
        slow.push_back(
            {(now - it->second.first) * 1e-3, (it->second.second - it->second.first) * 1e-3, t, c});
    }
  std::sort(slow.begin(), slow.end(),
            [](const Slow& a, const Slow& b) { return a.total_us > b.total_us; });
  for (int i = 0; i < worst && i < static_cast<int>(slow.size()); ++i)
    std::printf("slow: t %+.3f s client %2d total %9.1f us pipeline %9.1f us\n",
                (slow[i].t - t0) * 1e-9, slow[i].client, slow[i].total_us, slow[i].pipeline_us);
  std::printf(
      "clients %d, %zu IMU samples (%zu with a pose), speed %s, %llu dropped, %zu unmatched\n",
      n_clients, imu_samples, trace.size(), speed.c_str(),
      static_cast<unsigned long long>(dropped.load()), unmatched);
  total.print("total");
  pipeline.print("pipeline");
  socket.print("socket");
  return 0;
}
