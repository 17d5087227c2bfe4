#include "replay_progress.hpp"

#include <algorithm>
#include <charconv>
#include <fstream>
#include <string>

namespace geoposed::commands {
namespace {

/// The leading integer of the last data line of `file` (CSV or nmea.txt), if any.
std::optional<TimestampNs> last_timestamp(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary | std::ios::ate);
  if (!in) return std::nullopt;
  const std::streamoff size = in.tellg();
  const std::streamoff take = std::min<std::streamoff>(size, 8192);
  std::string tail(static_cast<std::size_t>(take), '\0');
  in.seekg(size - take);
  if (!in.read(tail.data(), take)) return std::nullopt;
  std::size_t end = tail.size();
  while (end > 0) {
    const std::size_t nl = tail.rfind('\n', end - 1);
    const std::size_t begin = nl == std::string::npos ? 0 : nl + 1;
    if (nl == std::string::npos && take < size) return std::nullopt;  // a line > 8 KiB
    const std::string_view line(tail.data() + begin, end - begin);
    TimestampNs t = 0;
    const auto r = std::from_chars(line.data(), line.data() + line.size(), t);
    if (r.ec == std::errc() && r.ptr != line.data()) return t;
    if (begin == 0) break;
    end = begin - 1;
  }
  return std::nullopt;
}

}  // namespace

std::optional<TimestampNs> session_end_ns(const SessionLayout& layout) {
  std::optional<TimestampNs> end;
  for (StreamId id : layout.streams)
    if (const auto t = last_timestamp(layout.data_file(id))) end = std::max(end.value_or(*t), *t);
  return end;
}

}  // namespace geoposed::commands
