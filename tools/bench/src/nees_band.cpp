#include "geoposed/bench/nees_band.hpp"

#include <limits>
#include <stdexcept>

#include "geoposed/fusion/chi_square.hpp"

namespace geoposed::bench {

Band average_nees_band(std::size_t runs, std::size_t dof, double confidence) {
  if (runs == 0 || dof == 0)
    throw std::domain_error("average_nees_band: runs and dof must be >= 1");
  if (dof > static_cast<std::size_t>(std::numeric_limits<int>::max()) / runs)
    throw std::domain_error("average_nees_band: runs * dof is too large");
  if (!(confidence > 0.0 && confidence < 1.0))
    throw std::domain_error("average_nees_band: confidence must be in (0, 1)");
  const double tail = 0.5 * (1.0 - confidence);
  const int k = static_cast<int>(runs * dof);
  const double n = static_cast<double>(runs);
  return {fusion::chi_square_quantile(tail, k) / n, fusion::chi_square_quantile(1.0 - tail, k) / n};
}

}  // namespace geoposed::bench
