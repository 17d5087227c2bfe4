#include "geoposed/drivers/nmea/writer.hpp"

#include "geoposed/drivers/nmea/parser.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>

namespace geoposed::drivers::nmea {

std::string nmea_sentence(std::string_view body) {
  return fmt::format("${}*{:02X}", body, nmea_checksum(body));
}

bool nmea_checksum_ok(std::string_view line) {
  if (line.size() < 4 || line.front() != '$') return false;
  const std::size_t star = line.rfind('*');
  if (star == std::string_view::npos || star + 3 != line.size()) return false;
  return fmt::format("{:02X}", nmea_checksum(line.substr(1, star - 1))) == line.substr(star + 1);
}

namespace {
std::string angle(double deg, int decimals, int degree_digits, char pos, char neg) {
  const char hemi = deg >= 0 ? pos : neg;
  const double a = std::abs(deg);
  const double scale = std::pow(10.0, decimals);
  // Work in integer units of 10^-decimals minutes so that rounding carries.
  const long long units = std::llround(a * 60.0 * scale);
  const long long per_degree = std::llround(60.0 * scale);
  const long long d = units / per_degree, m_units = units % per_degree;
  const long long m_int = m_units / static_cast<long long>(scale);
  const long long m_frac = m_units % static_cast<long long>(scale);
  return fmt::format("{:0{}d}{:02d}.{:0{}d},{}", d, degree_digits, m_int, m_frac, decimals, hemi);
}


}  // namespace

std::string nmea_latitude(double latitude_deg, int decimals) {
  return angle(latitude_deg, decimals, 2, 'N', 'S');
}
std::string nmea_longitude(double longitude_deg, int decimals) {
  return angle(longitude_deg, decimals, 3, 'E', 'W');
}

UtcFields utc_fields(std::int64_t utc_ns) {
  const long long cs = (utc_ns + 5'000'000) / 10'000'000;  // centiseconds (utc_ns >= 0)
  const long long secs = cs / 100;
  UtcFields f;
  f.centisecond = static_cast<int>(cs % 100);
  const long long day = secs / 86400, sod = secs % 86400;
  const std::chrono::year_month_day ymd{std::chrono::sys_days(std::chrono::days(day))};
  f.year = static_cast<int>(ymd.year());
  f.month = static_cast<int>(static_cast<unsigned>(ymd.month()));
  f.day = static_cast<int>(static_cast<unsigned>(ymd.day()));
  f.hour = static_cast<int>(sod / 3600);
  f.minute = static_cast<int>(sod / 60 % 60);
  f.second = static_cast<int>(sod % 60);
  return f;
}

std::int64_t utc_ns_from_civil(int year, int month, int day, int hour, int minute, double second) {
  using namespace std::chrono;
  const long long days_since_epoch =
      sys_days(std::chrono::year(year) / month / day).time_since_epoch().count();
  const long long s = days_since_epoch * 86400LL + hour * 3600LL + minute * 60LL;
  return s * 1'000'000'000LL + std::llround(second * 1e9);
}

std::string nmea_time(const UtcFields& f) {
  return fmt::format("{:02d}{:02d}{:02d}.{:02d}", f.hour, f.minute, f.second, f.centisecond);
}

std::string nmea_date(const UtcFields& f) {
  return fmt::format("{:02d}{:02d}{:02d}", f.day, f.month, f.year % 100);
}

}  // namespace geoposed::drivers::nmea
