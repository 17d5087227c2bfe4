#pragma once
// The consistency bands of NEES tests, from chi-square quantiles
// (fusion::chi_square_quantile, Boost.Math: exact, not Wilson-Hilferty, whose error is
// several per cent for 1-3 degrees of freedom).

#include <cstddef>

namespace geoposed::bench {

/// A two-sided probability band [lower, upper] for a statistic.
struct Band {
  double lower = 0.0;
  double upper = 0.0;
  bool contains(double x) const { return x >= lower && x <= upper; }
};

/// The band that the average of N independent chi-square(d) variables lies in with
/// probability `confidence` (two-sided, equal tails): chi2inv([a/2, 1-a/2], N*d) / N with
/// a = 1 - confidence. This is the Bar-Shalom band for the N-run average NEES of a d-dof
/// error. Requires runs >= 1, dof >= 1, N*d <= INT_MAX, 0 < confidence < 1 (throws
/// std::domain_error).
Band average_nees_band(std::size_t runs, std::size_t dof, double confidence = 0.95);

}  // namespace geoposed::bench
