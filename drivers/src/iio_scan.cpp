#include "geoposed/drivers/iio_scan.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>

namespace geoposed::drivers {
namespace {

bool read_uint(std::string_view& s, unsigned& out) {
  const char* end = s.data() + s.size();
  const auto [p, ec] = std::from_chars(s.data(), end, out);
  if (ec != std::errc() || p == s.data()) return false;
  s.remove_prefix(static_cast<std::size_t>(p - s.data()));
  return true;
}

std::optional<IioScanType> fail(std::string* error, const std::string& why) {
  if (error) *error = why;
  return std::nullopt;
}

std::uint64_t storage_word(const std::uint8_t* p, const IioScanType& t) {
  std::uint64_t v = 0;
  const std::size_t n = t.storage_bytes();
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t byte = t.big_endian ? i : n - 1 - i;  // most significant first
    v = (v << 8) | p[byte];
  }
  return v;
}

}  // namespace

std::optional<IioScanType> parse_iio_scan_type(std::string_view s, std::string* error) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ' || s.back() == '\r'))
    s.remove_suffix(1);
  const std::string text(s);
  IioScanType t;
  if (s.substr(0, 3) == "le:") {
    t.big_endian = false;
  } else if (s.substr(0, 3) == "be:") {
    t.big_endian = true;
  } else {
    return fail(error, "'" + text + "': must start with le: or be:");
  }
  s.remove_prefix(3);
  if (s.empty() || (s[0] != 's' && s[0] != 'u' && s[0] != 'f'))
    return fail(error, "'" + text + "': sign must be s, u or f");
  t.format = s[0];
  s.remove_prefix(1);
  if (!read_uint(s, t.bits) || s.empty() || s[0] != '/')
    return fail(error, "'" + text + "': expected BITS/STORAGEBITS");
  s.remove_prefix(1);
  if (!read_uint(s, t.storage_bits)) return fail(error, "'" + text + "': bad storage bits");
  if (!s.empty() && s[0] == 'X')
    return fail(error, "'" + text + "': repeated elements are not supported");
  if (s.substr(0, 2) == ">>") {
    s.remove_prefix(2);
    if (!read_uint(s, t.shift)) return fail(error, "'" + text + "': bad shift");
  }
  if (!s.empty()) return fail(error, "'" + text + "': unexpected '" + std::string(s) + "'");
  if (t.storage_bits != 8 && t.storage_bits != 16 && t.storage_bits != 32 && t.storage_bits != 64)
    return fail(error, "'" + text + "': storage bits must be 8, 16, 32 or 64");
  if (t.bits == 0 || t.bits + t.shift > t.storage_bits)
    return fail(error, "'" + text + "': bits + shift exceed the storage");
  if (t.format == 'f' && (t.bits != t.storage_bits || (t.bits != 32 && t.bits != 64) || t.shift))
    return fail(error, "'" + text + "': floats must be f32/32 or f64/64");
  return t;
}

std::size_t layout_scan(std::vector<IioChannel>& channels) {
  std::stable_sort(channels.begin(), channels.end(),
                   [](const IioChannel& a, const IioChannel& b) { return a.index < b.index; });
  std::size_t bytes = 0, largest = 0;
  for (IioChannel& c : channels) {
    const std::size_t n = c.type.storage_bytes();
    if (n == 0) continue;
    if (bytes % n) bytes += n - bytes % n;  // each element aligned to its own size
    c.byte_offset = bytes;
    bytes += n;
    largest = std::max(largest, n);
  }
  if (largest && bytes % largest) bytes += largest - bytes % largest;
  return bytes;
}

double iio_raw_value(const std::uint8_t* record, const IioChannel& c) {
  const IioScanType& t = c.type;
  const std::uint64_t word = storage_word(record + c.byte_offset, t);
  if (t.format == 'f') {
    if (t.bits == 32) {
      const std::uint32_t w32 = static_cast<std::uint32_t>(word);
      float f;
      std::memcpy(&f, &w32, sizeof f);
      return f;
    }
    double d;
    std::memcpy(&d, &word, sizeof d);
    return d;
  }
  return static_cast<double>(iio_raw_int(record, c));
}

std::int64_t iio_raw_int(const std::uint8_t* record, const IioChannel& c) {
  const IioScanType& t = c.type;
  if (t.format == 'f') {
    const double d = iio_raw_value(record, c);
    return std::isfinite(d) && std::abs(d) < 9.2e18 ? static_cast<std::int64_t>(d) : 0;
  }
  std::uint64_t v = storage_word(record + c.byte_offset, t) >> t.shift;
  if (t.bits < 64) v &= (std::uint64_t{1} << t.bits) - 1;
  if (t.format == 's' && t.bits < 64 && (v >> (t.bits - 1)) & 1) v |= ~std::uint64_t{0} << t.bits;
  return static_cast<std::int64_t>(v);
}

}  // namespace geoposed::drivers
