#pragma once
// FusionTrace: one CSV row per completed GNSS fix with what decides the filter's yaw, for
// tuning and diagnosis (`geoposed replay --fusion-trace FILE`): the filter's yaw and its
// sigma, the yaw GSF's yaw, sigma and strongest weight, the magnetometer calibration's
// state, and the counters of yaw resets and heading updates. Read-only on the estimator:
// the trace changes no result file (tests/daemon/fusion_trace_test.cpp).

#include <filesystem>
#include <fstream>

#include "geoposed/core/gnss_fix.hpp"
#include "geoposed/fusion/estimator.hpp"

namespace geoposed::pipeline {

class FusionTrace {
 public:
  /// Opens `path` and writes the header. Throws InputError naming the file on failure.
  explicit FusionTrace(const std::filesystem::path& path);
  /// One row: the estimator just after `fix` was given to it.
  void add(const GnssFix& fix, const fusion::Estimator& estimator);
  /// Flushes and checks the stream; throws InputError naming the file on a failed write.
  void finish();
  std::size_t rows() const { return rows_; }

 private:
  std::filesystem::path path_;
  std::ofstream out_;
  std::size_t rows_ = 0;
};

}  // namespace geoposed::pipeline
