#include "geoposed/drivers/nmea/tpv_json.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <iterator>

namespace geoposed::drivers::nmea {
namespace {

/// Appends v with `decimals` fixed decimals (as printf "%.*f", but zero never signed: the
/// same fix must print the same whatever rounding noise a frame rotation added), through
/// an integer for speed; the last digit may differ from printf's in half-way cases only.
void append_fixed(std::string& out, double v, int decimals) {
  static constexpr double kScale[] = {1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9};
  const double scaled = v * kScale[decimals];
  if (!(std::fabs(scaled) < 9e15)) {
    fmt::format_to(std::back_inserter(out), "{:.{}f}", v, decimals);
    return;
  }
  long long q = std::llround(scaled);
  if (q < 0) out += '-';  // a value that rounds to zero prints without a sign
  unsigned long long u = static_cast<unsigned long long>(q < 0 ? -q : q);
  char buf[32];
  int n = 0;
  do {
    buf[n++] = static_cast<char>('0' + u % 10);
    u /= 10;
  } while (u != 0 || n <= decimals);
  for (int i = n - 1; i >= 0; --i) {
    out += buf[i];
    if (i == decimals && decimals > 0) out += '.';
  }
}

void append_field(std::string& out, const char* key, const std::optional<double>& v,
                  int decimals) {
  if (!v || !std::isfinite(*v)) return;
  out += ",\"";
  out += key;
  out += "\":";
  append_fixed(out, *v, decimals);
}

}  // namespace

int tpv_status(GnssQuality quality) {
  switch (quality) {
    case GnssQuality::kDgps:
      return 2;
    case GnssQuality::kRtkFixed:
      return 3;
    case GnssQuality::kRtkFloat:
      return 4;
    case GnssQuality::kEstimated:
      return 5;
    case GnssQuality::kManual:
      return 7;
    case GnssQuality::kSimulation:
      return 8;
    case GnssQuality::kPps:
      return 9;
    default:
      return 0;
  }
}

void set_tpv_errors(const Eigen::Matrix3d& C, bool vertical, TpvReport& r) {
  const double ee = std::max(0.0, C(0, 0)), nn = std::max(0.0, C(1, 1)),
               uu = std::max(0.0, C(2, 2));
  r.epx_m = kTpvErrorScale * std::sqrt(ee);
  r.epy_m = kTpvErrorScale * std::sqrt(nn);
  r.eph_m = kTpvErrorScale * std::sqrt(ee + nn);
  if (vertical) {
    r.epv_m = kTpvErrorScale * std::sqrt(uu);
    r.sep_m = kTpvErrorScale * std::sqrt(ee + nn + uu);
  }
}

TpvReport tpv_report(const GnssFix& fix) {
  TpvReport r;
  r.mode = static_cast<int>(fix.mode);
  if (fix.has_position()) r.status = tpv_status(fix.quality);
  r.utc_unix_ns = fix.utc_unix_ns;
  if (!fix.has_position()) return r;
  r.lat_deg = fix.position.latitude_deg;
  r.lon_deg = fix.position.longitude_deg;
  const bool three_d = fix.mode == GnssFixMode::k3D;
  if (three_d) {
    if (fix.height_known) r.alt_hae_m = fix.position.height_m;
    r.alt_msl_m = fix.altitude_msl_m;
    r.geoid_sep_m = fix.geoid_separation_m;
  }
  if (fix.cov_enu) set_tpv_errors(*fix.cov_enu, three_d, r);
  r.track_deg = fix.track_deg;
  r.speed_mps = fix.speed_mps;
  r.climb_mps = fix.climb_mps;
  return r;
}

void append_iso8601_utc(std::int64_t unix_ns, std::string& out) {
  using namespace std::chrono;
  const sys_time<milliseconds> t = floor<milliseconds>(sys_time<nanoseconds>(nanoseconds(unix_ns)));
  const sys_days day = floor<days>(t);
  const year_month_day ymd(day);
  const hh_mm_ss<milliseconds> hms(t - day);
  char buf[32];
  auto put = [&](int pos, long long v, int digits) {
    for (int k = digits - 1; k >= 0; --k, v /= 10) buf[pos + k] = static_cast<char>('0' + v % 10);
  };
  put(0, static_cast<int>(ymd.year()), 4);
  buf[4] = '-';
  put(5, static_cast<unsigned>(ymd.month()), 2);
  buf[7] = '-';
  put(8, static_cast<unsigned>(ymd.day()), 2);
  buf[10] = 'T';
  put(11, hms.hours().count(), 2);
  buf[13] = ':';
  put(14, hms.minutes().count(), 2);
  buf[16] = ':';
  put(17, hms.seconds().count(), 2);
  buf[19] = '.';
  put(20, hms.subseconds().count(), 3);
  buf[23] = 'Z';
  out.append(buf, 24);
}

std::string iso8601_utc(std::int64_t unix_ns) {
  std::string s;
  append_iso8601_utc(unix_ns, s);
  return s;
}

void append_tpv_json(const TpvReport& r, std::string& out) {
  auto it = std::back_inserter(out);
  out += "{\"class\":\"TPV\"";
  if (!r.device.empty()) {
    out += ",\"device\":\"";
    out += r.device;  // a path or name without quotes or control characters
    out += '"';
  }
  if (r.status != 0) fmt::format_to(it, ",\"status\":{}", r.status);
  fmt::format_to(it, ",\"mode\":{}", r.mode);
  if (r.utc_unix_ns) {
    out += ",\"time\":\"";
    append_iso8601_utc(*r.utc_unix_ns, out);
    out += '"';
  }
  if (r.lat_deg && r.lon_deg) {
    append_field(out, "lat", r.lat_deg, 9);
    append_field(out, "lon", r.lon_deg, 9);
  }
  const bool three_d = r.mode == 3;
  if (three_d) {
    append_field(out, "altHAE", r.alt_hae_m, 4);
    append_field(out, "altMSL", r.alt_msl_m, 4);
    append_field(out, "alt", r.alt_msl_m, 4);
  }
  append_field(out, "epx", r.epx_m, 3);
  append_field(out, "epy", r.epy_m, 3);
  if (three_d) append_field(out, "epv", r.epv_m, 3);
  append_field(out, "track", r.track_deg, 4);
  append_field(out, "speed", r.speed_mps, 3);
  append_field(out, "climb", r.climb_mps, 3);
  if (three_d) append_field(out, "geoidSep", r.geoid_sep_m, 3);
  append_field(out, "eph", r.eph_m, 3);
  if (three_d) append_field(out, "sep", r.sep_m, 3);
  if (r.rx_time_ns) fmt::format_to(it, ",\"rx_time_ns\":{}", *r.rx_time_ns);
  out += '}';
}

std::string tpv_json(const TpvReport& report) {
  std::string s;
  append_tpv_json(report, s);
  return s;
}

void append_tpv_json(const GnssFix& fix, std::optional<std::int64_t> rx_time_ns, std::string& out) {
  TpvReport r = tpv_report(fix);
  r.rx_time_ns = rx_time_ns;
  append_tpv_json(r, out);
}

}  // namespace geoposed::drivers::nmea
