// Fuzz harness: bytes from a GNSS receiver's serial link, through the whole path the
// live driver, `geoposed gnss decode` and replay share: LineAssembler (any split, any
// junk) -> EpochAssembler (NmeaParser, epochs, dates, PPS) -> GnssFix -> TPV JSON.
//
// Input layout: byte 0 chooses the read sizes (serial reads split anywhere) and whether
// PPS edges and idle ticks are interleaved; the rest is the byte stream.
// Invariants: every TPV line is valid JSON (gpsd clients parse it); fixes have finite
// or absent positions; the assembler never holds more than its line bound.

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_target.hpp"
#include "geoposed/drivers/nmea/epoch_assembler.hpp"
#include "geoposed/drivers/nmea/line_assembler.hpp"
#include "geoposed/drivers/nmea/tpv_json.hpp"

using namespace geoposed;
using namespace geoposed::drivers::nmea;

namespace {

void check_fixes(std::vector<GnssFix>& fixes, TimestampNs rx_ns) {
  std::string tpv;
  for (const GnssFix& f : fixes) {
    tpv.clear();
    append_tpv_json(f, rx_ns, tpv);
    FUZZ_CHECK(nlohmann::json::accept(tpv));
  }
  fixes.clear();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::uint8_t mode = data[0];
  const std::string_view bytes(reinterpret_cast<const char*>(data + 1), size - 1);
  const std::size_t chunk = 1 + (mode & 0x1f);  // 1..32 bytes per read
  const bool with_pps = mode & 0x20;
  const bool with_ticks = mode & 0x40;

  EpochAssemblerConfig config;
  if (with_ticks) config.idle_complete_ns = 200'000'000;
  if (mode & 0x80) config.end_of_epoch = SentenceType::kGga;
  EpochAssembler epochs(config);
  LineAssembler lines(256);
  std::vector<GnssFix> fixes;

  TimestampNs rx = 1'000'000'000;
  std::uint64_t pps_seq = 0;
  for (std::size_t at = 0; at < bytes.size(); at += chunk) {
    rx += 10'000'000;  // 10 ms per read
    lines.feed(bytes.substr(at, chunk), rx, [&](std::string_view line, TimestampNs t) {
      epochs.add_line(line, t, fixes);
    });
    FUZZ_CHECK(lines.pending() <= 256);
    if (with_pps && rx % 1'000'000'000 == 0) epochs.add_pps(PpsEdge{rx, pps_seq++});
    if (with_ticks) epochs.tick(rx, fixes);
    check_fixes(fixes, rx);
  }
  epochs.flush(fixes);
  check_fixes(fixes, rx);
  return 0;
}
