#pragma once
// Rate bounds in Hz as periods in nanoseconds (subscription max_rate_hz, gpsd_rate_hz).
// The rates come from clients and configuration files: any double, so the conversion
// saturates instead of overflowing.

#include <cmath>
#include <limits>

#include "geoposed/core/time.hpp"

namespace geoposed::service {

/// The period [ns] of a rate bound of `hz`: 0 (no bound) for hz <= 0, NaN or +inf;
/// the largest DurationNs for a rate so low that its period does not fit.
inline DurationNs period_ns_of_rate(double hz) {
  if (!(hz > 0) || std::isinf(hz)) return 0;
  const double ns = 1e9 / hz;
  // 2^63 is exactly representable; every double below it converts without overflow.
  constexpr double kLimit = 9223372036854775808.0;
  if (!(ns < kLimit)) return std::numeric_limits<DurationNs>::max();
  return static_cast<DurationNs>(ns);
}

}  // namespace geoposed::service
