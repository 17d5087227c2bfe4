#pragma once
// The Earth's main magnetic field at a place and date, from a spherical-harmonic model with
// linear secular variation in NOAA/BGS's World Magnetic Model file format (WMM.COF): what a
// magnetometer should see once its own errors are removed, and where true north lies from
// magnetic north (the declination).
//
// The sum is GeographicLib's (SphericalHarmonic, Schmidt semi-normalised, Clenshaw
// summation) at the point's geocentric position on WGS84 (Geocentric), as its MagneticModel
// does; the coefficients come from NOAA's own file instead of GeographicLib's converted data
// files, which Debian does not package. The model shipped is WMM2025 (epoch 2025.0, valid to
// 2030.0), NOAA's WMM.COF byte for byte (core/data/WMM2025.COF, public domain: a work of the
// US government; see core/data/README.md), compiled into the library.
//
// Accuracy (NOAA): declination about 0.3-0.5 deg RMS worldwide; the crustal field and
// disturbances (steel, a car) are not in the model. A plain, immutable value: copies share
// the coefficients; field() is const and thread-safe.

#include <memory>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "geoposed/core/geodesy.hpp"
#include "geoposed/core/time.hpp"

namespace geoposed {

/// The model's field at one place and date (local East-North-Up at the point).
struct MagneticElements {
  Eigen::Vector3d b_ENU_nT = Eigen::Vector3d::Zero();  ///< the field vector [nT]
  Eigen::Vector3d b_dot_ENU_nT = Eigen::Vector3d::Zero();  ///< its secular variation [nT/yr]
  double declination_deg = 0.0;   ///< east of true north: true = magnetic + declination
  double inclination_deg = 0.0;   ///< below the horizontal (positive where the field points down)
  double horizontal_intensity_nT = 0.0;
  double total_intensity_nT = 0.0;
  double decimal_year = 0.0;      ///< the date it was evaluated at
  bool in_validity_period = false;  ///< the date lies in [valid_from, valid_until)
};

class MagneticFieldModel {
 public:
  /// Parses a WMM.COF text (header "EPOCH NAME DATE", rows "n m g h g_dot h_dot" in nT and
  /// nT/yr, closed by lines of 9s). Errors name `source` and the line (InputError).
  static MagneticFieldModel from_cof(std::string_view text, const std::string& source,
                                     double valid_years = 5.0);
  /// WMM2025, compiled in.
  static MagneticFieldModel wmm2025();

  /// The field at `at` (ellipsoidal height) on `decimal_year` (e.g. 2026.96). Outside the
  /// validity period the secular variation is extrapolated (in_validity_period false).
  MagneticElements field(const Geodetic& at, double decimal_year) const;

  const std::string& name() const;  ///< as in the file's header, e.g. "WMM-2025"
  double epoch() const;             ///< decimal year of the coefficients
  double valid_from() const;
  double valid_until() const;
  int degree() const;

 private:
  struct Coefficients;
  explicit MagneticFieldModel(std::shared_ptr<const Coefficients> c) : c_(std::move(c)) {}
  std::shared_ptr<const Coefficients> c_;
};

/// Decimal year of a civil UTC date (2026-12-18 -> 2026.963...), the model's time argument.
double decimal_year(int year, int month, int day);
/// Decimal year of a UTC time in nanoseconds since the Unix epoch.
double decimal_year_of_unix_ns(std::int64_t unix_ns);

}  // namespace geoposed
