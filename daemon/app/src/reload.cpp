#include "geoposed/app/reload.hpp"

#include <stdexcept>

#include "geoposed/core/error.hpp"

namespace geoposed::app {

ConfigReloader::ConfigReloader(std::filesystem::path file, Configuration running,
                               bool socket_overridden, bool gpsd_overridden)
    : file_(std::move(file)),
      running_(std::move(running)),
      socket_overridden_(socket_overridden),
      gpsd_overridden_(gpsd_overridden) {}

ReloadResult ConfigReloader::reload() {
  ReloadResult r;
  Configuration next;
  try {
    next = load_configuration(file_);
  } catch (const InputError& e) {
    r.error = e.what();
    return r;
  } catch (const std::exception& e) {  // not expected: the loader reports InputErrors
    r.error = file_.string() + ": " + e.what();
    return r;
  }
  r.loaded = true;
  service::ServiceConfig& cur = running_.service;
  const service::PublisherConfig &a = cur.publisher, &b = next.service.publisher;
  r.log_level_changed = next.service.log_level != cur.log_level;
  if (r.log_level_changed)
    r.applied.push_back("logging.level " + cur.log_level + " -> " + next.service.log_level);
  if (a.gpsd_rate_hz != b.gpsd_rate_hz) r.applied.push_back("service.gpsd_rate_hz");
  if (a.client_queue_frames != b.client_queue_frames) r.applied.push_back("service.client_queue");
  if (a.status_period_s != b.status_period_s) r.applied.push_back("service.status_period_s");
  if (a.socket_path != b.socket_path && !socket_overridden_)
    r.needs_restart.push_back("service.socket");
  if (a.socket_mode != b.socket_mode) r.needs_restart.push_back("service.socket_mode");
  if (a.socket_group != b.socket_group) r.needs_restart.push_back("service.socket_group");
  if (a.gpsd_address != b.gpsd_address && !gpsd_overridden_)
    r.needs_restart.push_back("service.gpsd");
  if (a.max_clients != b.max_clients) r.needs_restart.push_back("service.max_clients");
  if (a.max_gpsd_clients != b.max_gpsd_clients)
    r.needs_restart.push_back("service.max_gpsd_clients");
  if (a.idle_timeout_s != b.idle_timeout_s) r.needs_restart.push_back("service.idle_timeout_s");
  if (cur.state_directory != next.service.state_directory)
    r.needs_restart.push_back("service.state_directory");
  if (running_.restart_sections != next.restart_sections)
    r.needs_restart.push_back("devices/calibration/origin/fusion/slam/record");
  // Only what is applied is taken in: the rest stays as it runs.
  cur.log_level = next.service.log_level;
  cur.publisher.gpsd_rate_hz = b.gpsd_rate_hz;
  cur.publisher.client_queue_frames = b.client_queue_frames;
  cur.publisher.status_period_s = b.status_period_s;
  return r;
}

std::string join_or_nothing(const std::vector<std::string>& items) {
  std::string s;
  for (const auto& x : items) s += (s.empty() ? "" : ", ") + x;
  return s.empty() ? std::string("nothing") : s;
}

}  // namespace geoposed::app
