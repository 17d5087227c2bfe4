#pragma once
// LiveService: `geoposed run`, the live service, wired from its configuration file.
//
//   GnssDriver (serial NMEA + PPS) ─┐
//   IioImuDriver imu0, mag0 ────────┤
//   V4l2CameraDriver cam0 ──────────┴─ offer() ─► LivePipeline: queue ─► FusionStage
//                                                    ─► PublishingSink ─► Publisher
//                              (cam0 calibrated, slam.enabled) ─► SLAM thread ─► PublishingSink
//   run()'s thread: signalfd (SIGTERM/SIGINT/SIGQUIT stop, SIGHUP reload, SIGUSR1/2
//                   ignored) + the periodic status (StatusReporter)
//
// Signals are blocked in every thread (before any is started: construct the service
// on the main thread before starting others) and read from a signalfd: no work happens
// in a signal handler. SIGHUP re-reads the file (ConfigReloader): what can change at
// run time is applied, a file that no longer loads is logged with its error and the
// running configuration is kept. Stopping: drivers first (joined), then the queue
// drains through fusion, then the publisher delivers what is queued, closes and removes
// its socket.

#include <filesystem>
#include <memory>
#include <string>

namespace geoposed::app {

struct LiveServiceOptions {
  std::filesystem::path config;  ///< the configuration file (--config)
  std::string socket;            ///< overrides service.socket when not empty
  std::string gpsd;              ///< overrides service.gpsd when not empty
  std::string software_version = "0";
};

class LiveService {
 public:
  explicit LiveService(LiveServiceOptions options);
  ~LiveService();
  LiveService(const LiveService&) = delete;
  LiveService& operator=(const LiveService&) = delete;

  /// Loads the configuration, opens the devices and sockets, serves until a stop
  /// signal, stops cleanly. Returns the exit status (0). Throws InputError for a bad
  /// configuration, std::runtime_error for a device or socket that cannot be opened.
  int run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace geoposed::app
