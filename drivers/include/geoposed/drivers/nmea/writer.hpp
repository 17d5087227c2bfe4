#pragma once
// Writing NMEA 0183: sentence framing with its checksum, latitude/longitude fields, UTC
// time and date fields. Used by the simulator (sentences as receivers send them) and by
// the gpsd-compatible endpoint (sentences from the fused pose), so that both write what
// the parser (parser.hpp) reads.

#include <cstdint>
#include <string>
#include <string_view>

namespace geoposed::drivers::nmea {

/// "$" + body + "*" + the checksum as two upper-case hex digits (parser.hpp's
/// nmea_checksum); no line ending.
std::string nmea_sentence(std::string_view body);
/// True when `line` is "$BODY*HH" with the right checksum.
bool nmea_checksum_ok(std::string_view line);

/// "ddmm.mmmmm,N" (latitude) with `decimals` decimals of minutes; rounding carries into
/// the degrees (never "60.00000" minutes).
std::string nmea_latitude(double latitude_deg, int decimals);
/// "dddmm.mmmmm,E" (longitude).
std::string nmea_longitude(double longitude_deg, int decimals);

/// A UTC instant broken into civil fields (proleptic Gregorian calendar).
struct UtcFields {
  int year = 1970, month = 1, day = 1, hour = 0, minute = 0, second = 0;
  int centisecond = 0;
};
/// `utc_ns`: nanoseconds since 1970-01-01T00:00:00Z, rounded to centiseconds.
UtcFields utc_fields(std::int64_t utc_ns);
/// Nanoseconds since the Unix epoch of a civil UTC date and time.
std::int64_t utc_ns_from_civil(int year, int month, int day, int hour, int minute, double second);
/// "hhmmss.ss"
std::string nmea_time(const UtcFields& f);
/// "ddmmyy"
std::string nmea_date(const UtcFields& f);

}  // namespace geoposed::drivers::nmea
