#pragma once
// Chi-square distribution: CDF and inverse CDF (quantile), for NIS gating and NEES bands.
//
// The one chi-square of geoposed (fusion's gates, bench's consistency bands): Boost.Math's
// chi-squared distribution (the regularised incomplete gamma function and its inverse,
// accurate to a few ulp), header-only. Any degree of freedom >= 1.

namespace geoposed::fusion {

/// P(X <= x) for X ~ chi-square(dof). dof >= 1; x <= 0 gives 0, x = +inf gives 1.
/// Throws std::invalid_argument for dof < 1 or x NaN.
double chi_square_cdf(double x, int dof);

/// The x with chi_square_cdf(x, dof) == p, for p in (0, 1). Throws std::invalid_argument
/// for p outside (0, 1) (or NaN) or dof < 1.
double chi_square_quantile(double p, int dof);

}  // namespace geoposed::fusion
