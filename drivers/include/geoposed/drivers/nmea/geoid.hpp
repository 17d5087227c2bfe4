#pragma once
// The geoid separation N (height of the EGM96 geoid above the WGS84 ellipsoid) where a
// receiver does not send one, so that a fix's ellipsoidal height is known:
// HAE = MSL altitude + N.
//
// The model is EGM96 on a 15' grid, Debian's proj-data file `egm96_15.gtx`, interpolated
// bilinearly by PROJ (`+proj=vgridshift`). Agreement with the full EGM96 expansion is
// about 0.1 m outside high mountains; with receivers' own tables (often 1-10 degree
// grids) and gpsd's (docs/gnss.md) about 1 m.
//
// Each thread has its own PROJ context and grid handle, created on first use, so the
// functions may be called from any thread. When the grid file is missing (proj-data not
// installed) every lookup returns nullopt and the caller leaves the height unknown.

#include <optional>
#include <string>

namespace geoposed::drivers::nmea {

/// N at (latitude, longitude) in degrees [m]; nullopt when the grid is unavailable or
/// the position is not finite.
std::optional<double> egm96_separation_m(double latitude_deg, double longitude_deg);

/// Empty when the grid loads; else PROJ's reason (for a log line or a test message).
std::string egm96_unavailable_reason();

}  // namespace geoposed::drivers::nmea
