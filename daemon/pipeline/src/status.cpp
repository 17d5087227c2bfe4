#include "geoposed/pipeline/status.hpp"

namespace geoposed::pipeline {

PipelineStatus status_of(const FusionStage& stage) {
  PipelineStatus s;
  s.stage = stage.stats();
  s.offered = {s.stage.imu_samples, s.stage.mag_samples, s.stage.nmea_sentences,
               s.stage.pps_edges, s.stage.frames};
  s.nmea_rejected = stage.nmea().parser_stats().rejected();
  s.origin_known = stage.origin().has_value();
  s.filter_initialised = stage.estimator() && stage.estimator()->initialised();
  if (stage.estimator() && stage.estimator()->config().mag.calibrate)
    s.mag_calibration = stage.estimator()->mag_calibration();
  return s;
}

}  // namespace geoposed::pipeline
