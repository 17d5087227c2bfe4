#include "geoposed/app/live_drivers.hpp"

#include <stdexcept>

#include "geoposed/core/error.hpp"
#include "geoposed/drivers/gnss_driver.hpp"
#include "geoposed/drivers/gpiod_pps_source.hpp"
#include "geoposed/drivers/iio_imu_driver.hpp"
#include "geoposed/drivers/v4l2/camera_driver.hpp"

namespace geoposed::app {
namespace {

/// How long the drivers wait at most between attempts to reopen a lost device: a device
/// replugged after a long outage is open again within this (issue 16: GNSS fixes within
/// 2 s of a replug). A failed open of a missing path costs microseconds.
constexpr DurationNs kMaxReopenBackoffNs = 500'000'000;

}  // namespace

struct LiveDrivers::Impl {
  pipeline::DevicesConfig dev;
  std::filesystem::path config_file;
  LiveDriverCallbacks cb;
  std::unique_ptr<drivers::GnssDriver> gnss;
  struct Iio {
    std::string label;
    std::unique_ptr<drivers::IioImuDriver> driver;
  };
  std::vector<Iio> iio;
  std::unique_ptr<drivers::V4l2CameraDriver> camera;
  bool started = false;

  void make_gnss() {
    drivers::GnssDriverConfig gc;
    gc.serial.path = dev.gnss0->device;
    gc.serial.baud = dev.gnss0->baud;
    gc.serial.rtscts = dev.gnss0->rtscts;
    gc.max_backoff_ns = kMaxReopenBackoffNs;
    std::unique_ptr<drivers::PpsSource> pps;
    if (dev.pps0) {
      auto gpio = std::make_unique<drivers::GpiodPpsSource>(
          drivers::GpiodPpsConfig{dev.pps0->chip, dev.pps0->line, dev.pps0->active_low});
      if (!gpio->open()) throw std::runtime_error("devices.pps0: " + gpio->last_error());
      pps = std::move(gpio);
    }
    drivers::GnssDriverCallbacks g;
    g.on_sentence = [this](const NmeaSentence& s) { cb.on_sample(s); };
    g.on_pps = [this](const PpsEdge& e) { cb.on_sample(e); };
    gnss = std::make_unique<drivers::GnssDriver>(gc, g, std::move(pps));
  }

  void make_iio(const pipeline::IioDeviceConfig& c, const std::string& label) {
    drivers::IioDriverConfig ic;
    ic.label = label;
    ic.sampling_frequency_hz = c.sampling_frequency_hz;
    ic.buffer_length = c.buffer_length;
    ic.max_backoff_ns = kMaxReopenBackoffNs;
    if (!c.sysfs.empty()) {
      ic.paths = {c.sysfs, c.dev};
    } else {
      const auto found = drivers::find_iio_device(c.device, c.name);
      if (!found)
        throw InputError(config_file, "devices." + label + ": no IIO device named '" + c.name +
                                          "' in /sys/bus/iio/devices");
      ic.paths = *found;
      if (!c.dev.empty()) ic.paths.dev = c.dev;
    }
    drivers::IioDriverCallbacks i;
    if (label == "imu0") i.on_imu = [this](const ImuSample& s) { cb.on_sample(s); };
    i.on_mag = [this](const MagSample& s) { cb.on_sample(s); };
    iio.push_back({label, std::make_unique<drivers::IioImuDriver>(ic, i)});
  }

  void make_camera(const pipeline::CameraDeviceConfig& c) {
    drivers::V4l2CameraConfig vc;
    vc.label = "cam0";
    vc.stream.path = c.device;
    if (!c.format.empty()) vc.stream.format = drivers::parse_pixel_format(c.format);
    vc.stream.width = c.width;
    vc.stream.height = c.height;
    vc.stream.rate_hz = c.rate_hz;
    vc.stream.buffers = c.buffers;
    if (c.exposure_ms) vc.stream.exposure_s = *c.exposure_ms * 1e-3;
    vc.stream.decode = static_cast<bool>(cb.on_image);  // only what is consumed is decoded
    camera = std::make_unique<drivers::V4l2CameraDriver>(
        vc, [this](const drivers::CameraFrameOut& f) {
          const CameraFrame frame{f.capture.t_ns, f.index, {}};
          if (cb.on_image)
            cb.on_image(frame, f.capture.image);
          else
            cb.on_sample(frame);
        });
  }
};

LiveDrivers::LiveDrivers(const pipeline::DevicesConfig& devices,
                         const std::filesystem::path& config_file, LiveDriverCallbacks callbacks)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.dev = devices;
  s.config_file = config_file;
  s.cb = std::move(callbacks);
  if (s.dev.gnss0) s.make_gnss();
  if (s.dev.imu0) s.make_iio(*s.dev.imu0, "imu0");
  if (s.dev.mag0) s.make_iio(*s.dev.mag0, "mag0");
  if (s.dev.cam0) s.make_camera(*s.dev.cam0);
}

LiveDrivers::~LiveDrivers() { stop(); }

void LiveDrivers::start() {
  Impl& s = *impl_;
  s.started = true;
  if (s.gnss) s.gnss->start();
  for (Impl::Iio& d : s.iio) d.driver->start();
  if (s.camera) s.camera->start();
}

void LiveDrivers::stop() {
  Impl& s = *impl_;
  if (!s.started) return;
  s.started = false;
  if (s.gnss) s.gnss->stop();
  for (Impl::Iio& d : s.iio) d.driver->stop();
  if (s.camera) s.camera->stop();
}

std::vector<StatusReporter::Sensor> LiveDrivers::sensors() const {
  const Impl& s = *impl_;
  std::vector<StatusReporter::Sensor> v;
  if (s.gnss) {
    const drivers::GnssDriver* g = s.gnss.get();
    v.push_back({"gnss0", pipeline::kNmeaSample, [g](const pipeline::PipelineStatus&) {
                   return g->parser_stats().rejected() + g->hangups();
                 }});
    if (s.dev.pps0) v.push_back({"pps0", pipeline::kPpsSample, {}});
  }
  for (const Impl::Iio& d : s.iio) {
    const drivers::IioImuDriver* driver = d.driver.get();
    v.push_back({d.label, d.label == "imu0" ? pipeline::kImuSample : pipeline::kMagSample,
                 [driver](const pipeline::PipelineStatus&) {
                   const drivers::IioDriverStats is = driver->stats();
                   return is.bad_records + is.disconnects;
                 }});
  }
  if (s.camera) {
    const drivers::V4l2CameraDriver* cam = s.camera.get();
    v.push_back({"cam0", pipeline::kCameraSample,
                 [cam](const pipeline::PipelineStatus&) {
                   const drivers::V4l2CameraStats cs = cam->stats();
                   return cs.disconnects + cs.stream.bad_frames + cs.stream.bad_timestamps;
                 },
                 [cam](const pipeline::PipelineStatus&) { return cam->stats().stream.dropped; }});
  }
  return v;
}

std::string LiveDrivers::names() const {
  const pipeline::DevicesConfig& d = impl_->dev;
  std::string n;
  const auto add = [&](bool on, const char* name) {
    if (!on) return;
    if (!n.empty()) n += ' ';
    n += name;
  };
  add(d.gnss0.has_value(), "gnss0");
  add(d.pps0.has_value(), "pps0");
  add(d.imu0.has_value(), "imu0");
  add(d.mag0.has_value(), "mag0");
  add(d.cam0.has_value(), "cam0");
  return n;
}

}  // namespace geoposed::app
