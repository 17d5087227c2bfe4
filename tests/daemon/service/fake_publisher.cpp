// fake_publisher: a test-only stand-in for the pipeline. It publishes a deterministic
// synthetic pose stream (a 20 m circle at the configured rate, 200 Hz by default, plus
// GNSS fixes at 5 Hz) through the real Publisher and Notifier, so that the service's
// sockets, socket activation, sd_notify, and the gpsd endpoint can be tested with real
// processes before the fusion pipeline is wired in.
//
// Prints "socket PATH" and "gpsd ADDR" on stdout once serving, "done N" when the
// stream is over; writes the published body poses as TUM (--tum), as filter.tum would.

#include <CLI/CLI.hpp>
#include <cmath>
#include <csignal>
#include <iostream>
#include <thread>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "geoposed/core/tum.hpp"
#include "geoposed/service/notifier.hpp"
#include "geoposed/service/publisher.hpp"
#include "synthetic_stream.hpp"

namespace {
volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }
}  // namespace

int main(int argc, char** argv) {
  using namespace geoposed;
  CLI::App app{"fake_publisher: synthetic pose stream through the geoposed Publisher (tests)"};
  service::PublisherConfig cfg;
  cfg.socket_path.clear();
  double rate = 200.0;
  int count = 1000;
  unsigned wait_clients = 0;
  double linger_s = 0.0;
  std::string tum, mode = "0660";
  bool notify = false;
  app.add_option("--socket", cfg.socket_path, "pose socket path (unless socket-activated)");
  app.add_option("--socket-mode", mode, "octal mode of the socket");
  app.add_option("--gpsd", cfg.gpsd_address, "gpsd endpoint HOST:PORT or /path");
  app.add_option("--rate", rate, "poses per second (0: as fast as possible)");
  app.add_option("--count", count, "number of poses");
  app.add_option("--wait-clients", wait_clients, "start when this many clients subscribed");
  app.add_option("--linger", linger_s, "keep serving this long after the stream [s]");
  app.add_option("--queue", cfg.client_queue_frames, "per-client queue bound [frames]");
  app.add_option("--sndbuf", cfg.client_send_buffer, "SO_SNDBUF of client sockets [bytes]");
  app.add_option("--gpsd-rate", cfg.gpsd_rate_hz, "gpsd report rate bound [Hz]");
  app.add_option("--tum", tum, "write the published body poses here (TUM)");
  app.add_flag("--notify", notify, "sd_notify READY, STATUS and WATCHDOG (per pose)");
  CLI11_PARSE(app, argc, argv);
  spdlog::set_default_logger(spdlog::stderr_color_mt("fake_publisher"));
  cfg.socket_mode = static_cast<unsigned>(std::stoul(mode, nullptr, 8));
  cfg.software_version = "fake";
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);

  service::Publisher pub(cfg);
  try {
    pub.start();
  } catch (const std::exception& e) {
    std::cerr << "fake_publisher: " << e.what() << "\n";
    return 1;
  }
  service::Notifier notifier;
  std::cout << "socket " << pub.socket_path() << "\n";
  if (!pub.gpsd_address().empty()) std::cout << "gpsd " << pub.gpsd_address() << "\n";
  std::cout << std::flush;

  for (int n = 0; !g_stop && pub.stats().subscribed < wait_clients; ++n) {
    if (n % 200 == 199)
      spdlog::info("waiting for clients: {} of {} subscribed, {} connected", pub.stats().subscribed,
                   wait_clients, pub.stats().clients);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }

  const Geodetic origin = testing::kSyntheticOrigin;
  pub.set_origin(origin);
  CameraCalibration cam;
  cam.fu = cam.fv = 450;
  cam.pu = 320;
  cam.pv = 240;
  cam.width = 640;
  cam.height = 480;
  // Looking along body x with the image upright (x_C = -y_B, y_C = -z_B, z_C = x_B): the
  // gpsd endpoint's camera device frame (docs/gnss.md) is then the body frame itself.
  Eigen::Matrix3d R_B_C;
  R_B_C.col(0) = -Eigen::Vector3d::UnitY();
  R_B_C.col(1) = -Eigen::Vector3d::UnitZ();
  R_B_C.col(2) = Eigen::Vector3d::UnitX();
  cam.T_cam_imu.linear() = R_B_C.transpose();
  pub.publish(cam);
  if (notify) {
    notifier.ready();
    notifier.status("publishing a synthetic stream");
  }
  std::vector<StampedPose> published;
  const auto t0 = std::chrono::steady_clock::now();
  const std::int64_t utc0 = testing::kSyntheticUtcMinusHost;
  int i = 0;
  for (; i < count && !g_stop; ++i) {
    if (rate > 0) std::this_thread::sleep_until(t0 + std::chrono::duration<double>(i / rate));
    const PoseEstimate e = testing::synthetic_pose(i, rate > 0 ? rate : 200.0);
    if (i % 40 == 0) {
      GnssFix f;
      f.t_ns = e.t_ns;
      f.rx_ns = e.t_ns + 30'000'000;
      f.utc_unix_ns = utc0 + e.t_ns;
      f.utc_time_of_day_ns = *f.utc_unix_ns % 86'400'000'000'000LL;
      f.mode = GnssFixMode::k3D;
      f.quality = GnssQuality::kDgps;
      f.position = EnuFrame(origin).to_geodetic(e.p_WX);
      f.altitude_msl_m = f.position.height_m - 47.0;
      f.geoid_separation_m = 47.0;
      f.hdop = 0.8;
      f.vdop = 1.2;
      f.pdop = 1.4;
      f.satellites_used = 12;
      pub.publish(f);
    }
    pub.publish(e);
    if (!tum.empty()) published.push_back({e.t_ns, Pose{e.q_WX, e.p_WX}});
    if (notify) notifier.watchdog();  // progress of the (fake) estimator
  }
  if (!tum.empty()) write_tum(tum, published);
  std::cout << "done " << i << "\n" << std::flush;
  if (notify) notifier.status("stream finished");
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(linger_s);
  while (!g_stop && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (notify) notifier.stopping();
  pub.stop();
  return 0;
}
