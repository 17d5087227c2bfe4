#include "geoposed/app/status_reporter.hpp"

#include <fmt/format.h>

namespace geoposed::app {

StatusReporter::StatusReporter(std::vector<Sensor> sensors, Clock::time_point start,
                               const CalibrationKeeper* keeper)
    : sensors_(std::move(sensors)), meters_(sensors_.size()), last_(start), keeper_(keeper) {}

std::string StatusReporter::state_of(const pipeline::PipelineStatus& s) {
  if (!s.origin_known) return "waiting for a GNSS fix";
  if (!s.filter_initialised) return "initialising the filter";
  return "tracking";
}

service::StatusReport StatusReporter::report(const pipeline::PipelineStatus& s,
                                             Clock::time_point now) {
  service::StatusReport st;
  st.filter_initialised = s.filter_initialised;
  st.state = state_of(s) + ", " + std::to_string(s.stage.gnss_fixes_with_position) + " fixes";
  const double dt = std::chrono::duration<double>(now - last_).count();
  for (std::size_t i = 0; i < sensors_.size(); ++i) {
    const Sensor& sensor = sensors_[i];
    const std::uint64_t count = s.offered[sensor.kind];
    const std::uint64_t delta = count >= meters_[i].last ? count - meters_[i].last : 0;
    meters_[i].last = count;
    service::StatusReport::Sensor out;
    out.name = sensor.name;
    out.rate_hz = dt > 0 ? static_cast<double>(delta) / dt : 0.0;
    out.samples = count;
    out.dropped = s.dropped[sensor.kind] + (sensor.device_dropped ? sensor.device_dropped(s) : 0);
    out.errors = sensor.errors ? sensor.errors(s) : 0;
    st.sensors.push_back(out);
  }
  if (s.mag_calibration)
    st.mag_calibration = keeper_ ? keeper_->report(*s.mag_calibration)
                                 : CalibrationKeeper::describe(*s.mag_calibration);
  if (s.slam) {
    service::SlamReport r;
    r.state = s.slam->state;
    r.frames = s.slam->frames;
    r.frames_tracked = s.slam->frames_tracked;
    r.frames_dropped = s.slam->frames_dropped;  // live: SLAM was behind (replay: 0, it waits)
    r.keyframes = s.slam->keyframes;
    r.map_points = s.slam->map_points;
    r.maps = s.slam->maps;
    r.tracking_losses = s.slam->tracking_losses;
    r.images_skipped = s.slam->images_skipped;
    st.slam = r;
  }
  last_ = now;
  return st;
}

std::string StatusReporter::summary(const service::StatusReport& st) {
  std::string line = st.state;
  for (const auto& s : st.sensors)
    line += fmt::format(", {} {:.0f} Hz", s.name, s.rate_hz) +
            (s.dropped ? fmt::format(" ({} dropped)", s.dropped) : "");
  if (st.mag_calibration)
    line += st.mag_calibration->converged ? ", mag calibrated" : ", mag calibrating";
  if (st.slam)
    line += fmt::format(", SLAM {}, {} keyframes", st.slam->state, st.slam->keyframes) +
            (st.slam->frames_dropped ? fmt::format(" ({} frames dropped)", st.slam->frames_dropped)
                                     : "");
  return line;
}

std::vector<StatusReporter::Sensor> replay_sensors(bool imu0, bool mag0, bool gnss0, bool pps0) {
  std::vector<StatusReporter::Sensor> v;
  if (gnss0)
    v.push_back({"gnss0", pipeline::kNmeaSample,
                 [](const pipeline::PipelineStatus& s) { return s.nmea_rejected; }});
  if (pps0) v.push_back({"pps0", pipeline::kPpsSample, {}});
  if (imu0) v.push_back({"imu0", pipeline::kImuSample, {}});
  if (mag0) v.push_back({"mag0", pipeline::kMagSample, {}});
  return v;
}

}  // namespace geoposed::app
