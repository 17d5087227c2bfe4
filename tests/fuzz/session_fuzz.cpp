// Fuzz harness: a session's data files (../shared/spec/session-format.md) as
// SessionReader reads them: imu0/mag0/pps0/cam0 CSV rows, gnss0/nmea.txt lines, ground
// truth rows. A recording can hold anything a disk or a crashed recorder leaves.
//
// In memory: the input is fed to StreamRows (stream_rows.hpp), the row layer that
// SessionReader reads every stream file through, from an istream over the input, so
// no file is written per input (the file-opening layer above it is SessionReader's
// own tests' business). Input layout: byte 0 chooses the stream; the rest is that
// stream's data file. Invariants: nothing throws for a row; every row is either a
// sample or a skipped row with a reason (samples + skipped = data rows); timestamps
// never decrease; every skipped row names the file and a line within it.

#include <algorithm>
#include <array>
#include <filesystem>
#include <istream>
#include <streambuf>
#include <string>
#include <string_view>

#include "fuzz_target.hpp"
#include "geoposed/core/session.hpp"
#include "geoposed/core/stream_rows.hpp"

using namespace geoposed;

namespace {

constexpr std::array<StreamId, 6> kStreams = {StreamId::kImu0,  StreamId::kMag0,
                                              StreamId::kPps0,  StreamId::kCam0,
                                              StreamId::kGnss0, StreamId::kGroundTruth};

/// A read-only streambuf over the fuzzer's bytes (no copy).
struct MemoryBuf : std::streambuf {
  MemoryBuf(const char* p, std::size_t n) {
    char* b = const_cast<char*>(p);  // never written: no overflow/putback into it
    setg(b, b, b + n);
  }
};

/// Rows as the reader counts them: lines not blank and not a '#' comment.
std::size_t data_rows(std::string_view text) {
  std::size_t rows = 0;
  for (std::size_t start = 0; start <= text.size();) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(start, end - start);
    const auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; };
    while (!line.empty() && blank(line.front())) line.remove_prefix(1);
    if (!line.empty() && line.front() != '#') ++rows;
    start = end + 1;
  }
  return rows;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const StreamId id = kStreams[data[0] % kStreams.size()];
  const std::string_view text(reinterpret_cast<const char*>(data + 1), size - 1);
  MemoryBuf buf(text.data(), text.size());
  std::istream in(&buf);
  const std::filesystem::path dir = std::filesystem::path("/session") / folder_name(id);
  const std::filesystem::path file = dir / data_file_name(id);
  StreamRows rows(id, dir, file, in);
  const std::size_t lines =
      1 + static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
  std::size_t samples = 0, skipped = 0;
  const StreamRows::SkipFn skip = [&](const SkippedRow& r) {
    FUZZ_CHECK(r.file == file && r.line >= 1 && r.line <= lines && !r.reason.empty());
    ++skipped;
  };
  bool first = true;
  TimestampNs last = 0;
  while (const auto s = rows.read(skip)) {
    const TimestampNs t = timestamp_of(*s);
    FUZZ_CHECK(first || t >= last);
    first = false;
    last = t;
    ++samples;
  }
  FUZZ_CHECK(!rows.read(skip));  // the end stays the end
  FUZZ_CHECK(samples + skipped == data_rows(text));
  return 0;
}
