#pragma once
// The layout of a Linux IIO buffer "scan" (one record of all enabled channels), as the
// sysfs ABI describes it (Documentation/ABI/testing/sysfs-bus-iio):
//
//   scan_elements/in_<channel>_type   "[be|le]:[s|u|f]BITS/STORAGEBITS[>>SHIFT]"
//   scan_elements/in_<channel>_index  position of the channel in the record
//
// Channels appear in index order; each starts at a multiple of its own storage size
// (padding before it as needed), and the record is padded to a multiple of the largest
// storage size (so the s64 timestamp after three s16 values sits at byte 8, and the
// record is 16 bytes). A value is the storage word in its byte order, shifted right by
// SHIFT, masked to BITS and sign-extended for 's'; the physical value is
// (raw + offset) * scale. Pure code: no I/O.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace geoposed::drivers {

struct IioScanType {
  bool big_endian = false;
  char format = 's';          ///< 's' signed, 'u' unsigned, 'f' IEEE 754 float
  unsigned bits = 0;          ///< valid bits (1 ... storage_bits)
  unsigned storage_bits = 0;  ///< 8, 16, 32 or 64
  unsigned shift = 0;         ///< right shift before masking
  std::size_t storage_bytes() const { return storage_bits / 8; }
};

/// Parses a `_type` string ("le:s16/16>>0", "be:u12/16>>4", "le:s64/64>>0", "le:f32/32").
/// Trailing whitespace (the newline sysfs adds) is allowed. On failure returns nullopt
/// and says why in `error`. Repeated elements ("X2") are not supported (an error).
std::optional<IioScanType> parse_iio_scan_type(std::string_view text, std::string* error = nullptr);

/// One enabled channel of the scan.
struct IioChannel {
  std::string name;  ///< e.g. "accel_x", "anglvel_z", "magn_y", "timestamp"
  int index = 0;
  IioScanType type;
  double scale = 1.0;  ///< physical = (raw + offset) * scale
  double offset = 0.0;
  std::size_t byte_offset = 0;  ///< set by layout_scan
};

/// Sorts `channels` by index, sets each byte_offset, returns the record size in bytes
/// (0 for no channels).
std::size_t layout_scan(std::vector<IioChannel>& channels);

/// The raw value of `channel` in `record` (which holds at least its bytes): integers
/// shifted, masked and sign-extended; floats as they are.
double iio_raw_value(const std::uint8_t* record, const IioChannel& channel);
/// The same as a 64-bit integer (for timestamps; floats are truncated).
std::int64_t iio_raw_int(const std::uint8_t* record, const IioChannel& channel);
/// (raw + offset) * scale.
inline double iio_value(const std::uint8_t* record, const IioChannel& channel) {
  return (iio_raw_value(record, channel) + channel.offset) * channel.scale;
}

}  // namespace geoposed::drivers
