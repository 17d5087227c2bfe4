#pragma once
// LiveDrivers: the device drivers of a configuration's `devices:` section, built and
// wired once for every command that reads live devices (`geoposed run`, `geoposed
// record`): GnssDriver (serial NMEA with receive times [+ libgpiod PPS]), IioImuDriver
// for imu0 and mag0, V4l2CameraDriver for cam0. Each driver runs on its own thread and
// hands its samples to the callbacks on that thread (keep them short: push into a
// queue). Constructing opens nothing but the PPS line and resolves IIO devices by name;
// start() starts the threads, stop() stops and joins them (idempotent; the destructor).

#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "geoposed/app/status_reporter.hpp"
#include "geoposed/core/samples.hpp"
#include "geoposed/pipeline/pipeline_config.hpp"

namespace cv {
class Mat;
}

namespace geoposed::drivers {
class GnssDriver;
class IioImuDriver;
class V4l2CameraDriver;
}  // namespace geoposed::drivers

namespace geoposed::app {

struct LiveDriverCallbacks {
  /// Every sample (a camera frame without its image unless `on_image` is set).
  std::function<void(Sample)> on_sample;
  /// When set, cam0 frames come here with their decoded 8-bit grey image instead
  /// (the camera then decodes every frame: what `record` needs, `run` does not).
  std::function<void(const CameraFrame&, const cv::Mat&)> on_image;
};

class LiveDrivers {
 public:
  /// Throws InputError naming `config_file` (an IIO device not found by name) or
  /// std::runtime_error (a PPS line that cannot be opened).
  LiveDrivers(const pipeline::DevicesConfig& devices, const std::filesystem::path& config_file,
              LiveDriverCallbacks callbacks);
  ~LiveDrivers();
  LiveDrivers(const LiveDrivers&) = delete;
  LiveDrivers& operator=(const LiveDrivers&) = delete;

  void start();
  void stop();

  /// The status sensors: the configured devices, with their drivers' error counters.
  std::vector<StatusReporter::Sensor> sensors() const;
  /// "gnss0 imu0 mag0 cam0": the devices configured, for the log.
  std::string names() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace geoposed::app
