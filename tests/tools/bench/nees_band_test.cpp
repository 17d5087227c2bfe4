// The N-run average NEES band, against chi-square quantiles and the published table:
// NIST/SEMATECH e-Handbook of Statistical Methods, section 1.3.6.7.4 "Critical Values of
// the Chi-Square Distribution" (values given there to 3 decimals).

#include <gtest/gtest.h>

#include <stdexcept>

#include "geoposed/bench/nees_band.hpp"
#include "geoposed/fusion/chi_square.hpp"

namespace geoposed::bench {
namespace {

using fusion::chi_square_quantile;

TEST(NeesBand, AverageNeesBandIsScaledQuantileOfNd) {
  // 20 runs of a 15-dof error: chi2inv([0.025, 0.975], 300) / 20.
  const Band b = average_nees_band(20, 15);
  EXPECT_NEAR(b.lower, chi_square_quantile(0.025, 300) / 20, 1e-12);
  EXPECT_NEAR(b.upper, chi_square_quantile(0.975, 300) / 20, 1e-12);
  EXPECT_NEAR(b.lower, 12.696, 0.001);
  EXPECT_NEAR(b.upper, 17.494, 0.001);
  EXPECT_TRUE(b.contains(15.0));
  EXPECT_FALSE(b.contains(12.5));
  EXPECT_FALSE(b.contains(17.6));
  // One run of a 3-dof error: the single-sample band (NIST: 0.216 and 9.348).
  const Band one = average_nees_band(1, 3);
  EXPECT_NEAR(one.lower, 0.216, 0.0005);
  EXPECT_NEAR(one.upper, 9.348, 0.0005);
  // 90%: the 0.05 and 0.95 quantiles (NIST, 6 dof: 1.635 and 12.592).
  const Band six = average_nees_band(1, 6, 0.90);
  EXPECT_NEAR(six.lower, 1.635, 0.0005);
  EXPECT_NEAR(six.upper, 12.592, 0.0005);
}

TEST(NeesBand, RejectsBadArguments) {
  EXPECT_THROW(average_nees_band(0, 3), std::domain_error);
  EXPECT_THROW(average_nees_band(3, 0), std::domain_error);
  EXPECT_THROW(average_nees_band(3, 3, 1.0), std::domain_error);
  EXPECT_THROW(average_nees_band(3, 3, 0.0), std::domain_error);
  EXPECT_THROW(average_nees_band(std::size_t{1} << 40, 15), std::domain_error);
}

}  // namespace
}  // namespace geoposed::bench
