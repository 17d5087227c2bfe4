#include "geoposed/fusion/chi_square.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace geoposed::fusion {
namespace {

// Closed forms: dof 2 is exponential, P(x) = 1 - exp(-x/2); dof 1 is a squared normal,
// P(x) = erf(sqrt(x/2)).
TEST(ChiSquare, CdfMatchesClosedForms) {
  for (double x : {0.01, 0.5, 1.0, 3.0, 7.5, 20.0, 60.0}) {
    EXPECT_NEAR(chi_square_cdf(x, 2), 1.0 - std::exp(-x / 2.0), 1e-14) << x;
    EXPECT_NEAR(chi_square_cdf(x, 1), std::erf(std::sqrt(x / 2.0)), 1e-14) << x;
  }
  // dof 4: P(x) = 1 - exp(-x/2) (1 + x/2).
  for (double x : {0.3, 4.0, 12.0}) {
    EXPECT_NEAR(chi_square_cdf(x, 4), 1.0 - std::exp(-x / 2.0) * (1.0 + x / 2.0), 1e-14);
  }
  EXPECT_EQ(chi_square_cdf(0.0, 3), 0.0);
  EXPECT_EQ(chi_square_cdf(-1.0, 3), 0.0);
  EXPECT_EQ(chi_square_cdf(std::numeric_limits<double>::infinity(), 3), 1.0);
}

TEST(ChiSquare, QuantileInvertsCdf) {
  for (int dof : {1, 2, 3, 4, 6, 15, 300}) {
    for (double p : {0.025, 0.5, 0.95, 0.975, 0.99, 0.999}) {
      const double x = chi_square_quantile(p, dof);
      EXPECT_NEAR(chi_square_cdf(x, dof), p, 1e-12) << dof << " " << p;
    }
  }
  // dof 2 is exponential with mean 2: quantile = -2 ln(1 - p), exactly.
  for (double p : {0.001, 0.1, 0.5, 0.95, 0.999999}) {
    const double x = -2.0 * std::log1p(-p);
    EXPECT_NEAR(chi_square_quantile(p, 2), x, 1e-12 * (1 + x)) << p;
  }
}

struct TableRow {
  int dof;
  double lower_025, lower_05, upper_95, upper_975, upper_99, upper_999;
};

// Critical values as tabulated in the NIST/SEMATECH e-Handbook of Statistical Methods,
// section 1.3.6.7.4 (https://www.itl.nist.gov/div898/handbook/eda/section3/eda3674.htm,
// 3 decimals): "lower-tail" columns 0.025 and 0.05, "upper-tail" columns 0.05, 0.025,
// 0.01 and 0.001 (i.e. P = 0.95, 0.975, 0.99, 0.999).
constexpr TableRow kNist[] = {
    {1, 0.001, 0.004, 3.841, 5.024, 6.635, 10.828},
    {2, 0.051, 0.103, 5.991, 7.378, 9.210, 13.816},
    {3, 0.216, 0.352, 7.815, 9.348, 11.345, 16.266},
    {6, 1.237, 1.635, 12.592, 14.449, 16.812, 22.458},
    {10, 3.247, 3.940, 18.307, 20.483, 23.209, 29.588},
    {15, 6.262, 7.261, 24.996, 27.488, 30.578, 37.697},
    {30, 16.791, 18.493, 43.773, 46.979, 50.892, 59.703},
    {100, 74.222, 77.929, 124.342, 129.561, 135.807, 149.449},
};

TEST(ChiSquare, QuantilesMatchNistTable) {
  for (const TableRow& r : kNist) {
    SCOPED_TRACE(r.dof);
    EXPECT_NEAR(chi_square_quantile(0.025, r.dof), r.lower_025, 5e-4);
    EXPECT_NEAR(chi_square_quantile(0.05, r.dof), r.lower_05, 5e-4);
    EXPECT_NEAR(chi_square_quantile(0.95, r.dof), r.upper_95, 5e-4);
    EXPECT_NEAR(chi_square_quantile(0.975, r.dof), r.upper_975, 5e-4);
    EXPECT_NEAR(chi_square_quantile(0.99, r.dof), r.upper_99, 5e-4);
    EXPECT_NEAR(chi_square_quantile(0.999, r.dof), r.upper_999, 5e-4);
  }
}

TEST(ChiSquare, RejectsBadArguments) {
  EXPECT_THROW(chi_square_quantile(0.0, 3), std::invalid_argument);
  EXPECT_THROW(chi_square_quantile(1.0, 3), std::invalid_argument);
  EXPECT_THROW(chi_square_quantile(0.5, 0), std::invalid_argument);
  EXPECT_THROW(chi_square_quantile(std::nan(""), 3), std::invalid_argument);
  EXPECT_THROW(chi_square_cdf(1.0, 0), std::invalid_argument);
  EXPECT_THROW(chi_square_cdf(std::nan(""), 3), std::invalid_argument);
}

}  // namespace
}  // namespace geoposed::fusion
