#pragma once
// StatusReporter: the one status provider of `geoposed run` and `geoposed replay`.
//
// It turns a pipeline::PipelineStatus (LivePipeline::stats() in run, the StatusBoard
// the replay keeps in replay) into the service's StatusReport: the state line
// ("tracking, 12 fixes"), whether the filter is initialised, and per sensor its
// samples, rate since the previous report, drops and errors. Both commands publish
// what it makes, so `geoposectl status` reads the same thing from both.
//
// A plain object (no thread, no clock of its own): the caller passes the time.

#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "geoposed/app/calibration_keeper.hpp"
#include "geoposed/pipeline/status.hpp"
#include "geoposed/service/publisher.hpp"

namespace geoposed::app {

class StatusReporter {
 public:
  using Clock = std::chrono::steady_clock;
  struct Sensor {
    std::string name;          ///< "imu0", "gnss0", ...
    pipeline::SampleKind kind;  ///< which counters are its samples
    /// Its error count (bad records, rejected sentences, disconnects); none: 0.
    std::function<std::uint64_t(const pipeline::PipelineStatus&)> errors;
    /// Samples the device itself lost (a camera's skipped sequence numbers), added to the
    /// queue's drops; none: 0.
    std::function<std::uint64_t(const pipeline::PipelineStatus&)> device_dropped = {};
  };

  /// `start`: the time the counters started from (the first report's rates divide by
  /// the time since).
  /// `keeper`: where the magnetometer calibration is kept (run); none: replay, whose
  /// calibration is described as learned.
  StatusReporter(std::vector<Sensor> sensors, Clock::time_point start,
                 const CalibrationKeeper* keeper = nullptr);

  /// The report at `now`; rates are over the time since the previous report.
  service::StatusReport report(const pipeline::PipelineStatus& status, Clock::time_point now);

  /// "waiting for a GNSS fix", "initialising the filter" or "tracking".
  static std::string state_of(const pipeline::PipelineStatus& status);
  /// One line for sd_notify STATUS= and the log: "tracking, 3 fixes, imu0 200 Hz, ...",
  /// then ", mag calibrated" / ", mag calibrating" and ", SLAM tracking, 12 keyframes".
  static std::string summary(const service::StatusReport& report);

 private:
  struct Meter {
    std::uint64_t last = 0;
  };
  std::vector<Sensor> sensors_;
  std::vector<Meter> meters_;
  Clock::time_point last_;
  const CalibrationKeeper* keeper_ = nullptr;
};

/// The sensors of a replayed session's streams (imu0, mag0, gnss0, pps0 as present);
/// gnss0's errors are the sentences the NMEA parser rejected.
std::vector<StatusReporter::Sensor> replay_sensors(bool imu0, bool mag0, bool gnss0, bool pps0);

}  // namespace geoposed::app
