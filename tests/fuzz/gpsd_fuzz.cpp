// Fuzz harness: what a client writes to the gpsd-compatible endpoint, through the
// server's side of the gpsd protocol without sockets: GpsdRequestSplitter and
// parse_gpsd_command (gpsd_requests.hpp) and a GpsdSession answering on a recording
// Link, then the fan-out of a fused state and a fix to it (whatever ?WATCH it set).
//
// Input layout: byte 0's low 7 bits choose the read size (a socket delivers any split),
// its high bit sends the rest twice (so that inputs within libFuzzer's -max_len=8192
// reach the 8192-byte request bound); the rest is the byte stream. Invariants: nothing throws; every reply is CRLF-terminated lines,
// each a JSON object with a "class" (or an NMEA sentence with a valid checksum); every
// command gets a reply; the client is closed only for a request over the bound, and
// then as an error; the splitter buffers at most the bound plus one read; splitting is
// invariant under how the bytes are cut (unless the bound is hit); the watching count
// returns to where it was when the session closes.

#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "../daemon/service/recording_link.hpp"  // the unit tests' socketless Link
#include "fuzz_target.hpp"
#include "geoposed/service/gpsd_protocol.hpp"
#include "geoposed/service/gpsd_requests.hpp"

using namespace geoposed;
using namespace geoposed::service;

namespace {

bool valid_nmea(std::string_view s) {
  if (s.size() < 4 || s[0] != '$' || s[s.size() - 3] != '*') return false;
  unsigned x = 0;
  for (char c : s.substr(1, s.size() - 4)) x ^= static_cast<unsigned char>(c);
  char hex[3];
  std::snprintf(hex, sizeof hex, "%02X", x);
  return s.substr(s.size() - 2) == hex;
}

/// Checks every line of `frames`; returns how many lines there were.
std::size_t check_lines(const std::vector<std::string>& frames) {
  std::size_t lines = 0;
  for (const std::string& f : frames) {
    std::string_view rest = f;
    FUZZ_CHECK(rest.size() >= 2 && rest.substr(rest.size() - 2) == "\r\n");
    while (!rest.empty()) {
      const std::size_t end = rest.find("\r\n");
      FUZZ_CHECK(end != std::string_view::npos);
      const std::string_view line = rest.substr(0, end);
      if (!line.empty() && line[0] == '$') {
        FUZZ_CHECK(valid_nmea(line));
      } else {
        const auto j = nlohmann::json::parse(line, nullptr, false);
        FUZZ_CHECK(!j.is_discarded() && j.is_object());
        FUZZ_CHECK(j.contains("class") && j["class"].is_string());
      }
      rest.remove_prefix(end + 2);
      ++lines;
    }
  }
  return lines;
}

FusedState state_at(TimestampNs t, const GnssFix& fix) {
  FusedState s;
  s.pose.t_ns = t;
  s.pose.initialised = true;
  s.pose.p_WX = Eigen::Vector3d(12.5, -3.25, 1.0);
  s.pose.v_WX = Eigen::Vector3d(1.0, 0.5, 0.0);
  s.pose.covariance = Eigen::Matrix<double, 6, 6>::Identity() * 0.04;
  s.origin = {47.07, 15.44, 350.0};
  s.utc_unix_ns = 1'700'000'000'000'000'000LL + t;
  s.fix = fix;
  return s;
}

/// The commands `bytes` split into when cut every `chunk` bytes; false: the bound was hit.
bool split(std::string_view bytes, std::size_t chunk, std::vector<std::string>& out) {
  GpsdRequestSplitter s;
  std::string c;
  for (std::size_t at = 0; at < bytes.size(); at += chunk) {
    s.feed(bytes.substr(at, chunk));
    for (;;) {
      const auto r = s.next(c);
      if (r == GpsdRequestSplitter::Result::kTooLong) return false;
      if (r == GpsdRequestSplitter::Result::kNeedMore) break;
      out.push_back(c);
    }
    FUZZ_CHECK(s.buffered() <= kMaxGpsdRequestBytes + chunk);
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static GpsdProtocol protocol("fuzz", 10.0);
  static TimestampNs t = 1'000'000'000;
  if (size == 0) return 0;
  const std::size_t chunk = 1 + (data[0] & 0x7f);
  std::string stream(reinterpret_cast<const char*>(data + 1), size - 1);
  if (data[0] & 0x80) stream += stream;
  const std::string_view bytes = stream;

  // The pure parser: split invariance, and every command parses.
  std::vector<std::string> cut, whole;
  const bool cut_ok = split(bytes, chunk, cut);
  const bool whole_ok = split(bytes, bytes.size() + 1, whole);
  if (cut_ok && whole_ok) FUZZ_CHECK(cut == whole);
  for (const std::string& c : cut) {
    const GpsdCommand cmd = parse_gpsd_command(c);
    FUZZ_CHECK((cmd.verb == GpsdCommand::Verb::kInvalid) == !cmd.error.empty());
    const GpsdWatch w = apply_watch({}, cmd);
    if (cmd.verb == GpsdCommand::Verb::kWatch && cmd.enable.value_or(false) && !cmd.json &&
        !cmd.nmea && !cmd.raw.value_or(false))
      FUZZ_CHECK(w.enable && w.json);
  }

  // The session on a link.
  const std::uint32_t watching_before = protocol.watching();
  GnssFix fix;
  fix.t_ns = t;
  fix.mode = GnssFixMode::k3D;
  fix.quality = GnssQuality::kDgps;
  fix.hdop = 0.9;
  protocol.publish(fix);
  protocol.publish(state_at(t, fix));  // the state ?POLL reports
  testing::RecordingLink link;
  const std::unique_ptr<Session> session = testing::open_and_feed(protocol, link, bytes, chunk);
  if (link.is_open()) {
    FUZZ_CHECK(cut_ok);
    FUZZ_CHECK(link.requests == static_cast<int>(cut.size()));
  } else {
    FUZZ_CHECK(!cut_ok);
    FUZZ_CHECK(link.closed_for_error && link.closed_why == "request longer than 8192 bytes");
  }
  FUZZ_CHECK(check_lines(link.frames) >= 1 + static_cast<std::size_t>(link.requests));
  // The fan-out to what the client asked for.
  link.frames.clear();
  t += 1'000'000'000;  // due under the rate bound
  protocol.publish(state_at(t, fix));
  protocol.publish(fix);
  check_lines(link.frames);
  if (link.is_open()) link.close("fuzz input done", false);
  FUZZ_CHECK(protocol.watching() == watching_before);
  return 0;
}
