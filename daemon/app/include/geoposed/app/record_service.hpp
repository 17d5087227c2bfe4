#pragma once
// RecordService: `geoposed record`, the live devices of a configuration recorded into a
// session on disk (docs/recording.md).
//
//   LiveDrivers (the same devices and drivers as `run`) --offer()--> Recording:
//       bounded queue --> writer thread: SessionRecorder --> SessionWriter (+ images)
//   run()'s thread: signalfd (SIGTERM/SIGINT/SIGQUIT/SIGHUP: a clean stop), the
//                   --duration end, and the recording's failure (a write error)
//
// Stopping: the drivers first (joined), then the recording writes what is queued and
// closes the session. run() returns the exit status (0; 1 when a write failed) and the
// counters as one JSON object (rows per stream, images, drops, the origin).

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "geoposed/core/session.hpp"
#include "geoposed/pipeline/pipeline_config.hpp"

namespace geoposed::app {

struct RecordServiceOptions {
  std::filesystem::path config;  ///< the configuration file (--config)
  std::filesystem::path out;     ///< the session directory to create (--out)
  std::optional<double> duration_s;  ///< stop after this many seconds (--duration)
};

struct RecordResult {
  int exit_code = 0;
  std::string summary_json;  ///< the counters, one line
};

/// What session.yaml says for these devices: the configuration's calibration, origin and
/// blocks it lacks filled as `run` assumes them (gnss0: the antenna at the IMU; mag0: no
/// declination; imu0: the estimator's default noise model), each with a warning in
/// `warnings`. Throws InputError naming `config_file` for cam0 without calibration.cam0
/// (a session's camera needs its intrinsics).
SessionMetadata recording_metadata(const pipeline::PipelineConfig& config,
                                   const std::filesystem::path& config_file,
                                   std::vector<std::string>* warnings = nullptr);

class RecordService {
 public:
  explicit RecordService(RecordServiceOptions options);
  /// Throws InputError for a bad configuration or an --out that holds a session already,
  /// std::runtime_error for a device that cannot be opened. A write error during the
  /// recording is not thrown: it is logged, stops the recording and sets exit_code 1.
  RecordResult run();

 private:
  RecordServiceOptions options_;
};

}  // namespace geoposed::app
