#pragma once
// ConfigReloader: what `geoposed run` does with its configuration file on SIGHUP.
//
// It holds the configuration the service runs with. reload() reads the file again
// (app::load_configuration); a file that no longer loads changes nothing and says why
// (the InputError's "FILE:LINE: KEY: ..."). A file that loads changes what can change at
// run time (logging.level, service.gpsd_rate_hz, client_queue, status_period_s) and
// reports, without applying them, the changes that need a restart (sockets, limits,
// devices, calibration, origin, fusion).
//
// Invariant: running() is always a configuration that loaded, and it holds what the
// service actually runs with (a change that needs a restart is not taken into it, so a
// later reload compares against what runs).

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "geoposed/app/configuration.hpp"

namespace geoposed::app {

struct ReloadResult {
  bool loaded = false;
  std::string error;                       ///< why not, when !loaded
  std::vector<std::string> applied;        ///< "logging.level info -> debug", "service.client_queue"
  std::vector<std::string> needs_restart;  ///< "service.socket", "devices/calibration/origin/fusion/slam/record"
  bool log_level_changed = false;
};

class ConfigReloader {
 public:
  /// `socket_overridden` / `gpsd_overridden`: --socket / --gpsd were given, so the file's
  /// service.socket / service.gpsd do not apply (a change of them needs nothing).
  ConfigReloader(std::filesystem::path file, Configuration running, bool socket_overridden,
                 bool gpsd_overridden);

  ReloadResult reload();
  const Configuration& running() const { return running_; }
  const std::filesystem::path& file() const { return file_; }

 private:
  std::filesystem::path file_;
  Configuration running_;
  bool socket_overridden_, gpsd_overridden_;
};

/// "a, b" or "nothing", for log lines.
std::string join_or_nothing(const std::vector<std::string>& items);

}  // namespace geoposed::app
