// Fuzz harness: a session's data files (../shared/spec/session-format.md) as
// SessionReader reads them: imu0/mag0/pps0/cam0 CSV rows, gnss0/nmea.txt lines, ground
// truth rows. A recording can hold anything a disk or a crashed recorder leaves.
//
// Input layout: byte 0 chooses the stream; the rest is that stream's data file. Each
// stream has its own session folder (made once per process) whose session.yaml
// calibrates it. Invariants: the reader never throws for a row (only for files it
// cannot open); every row is either a sample or a skipped row with a reason
// (samples + skipped = data rows); each stream's timestamps never decrease.

#include <array>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <string_view>

#include "fuzz_target.hpp"
#include "geoposed/core/session.hpp"
#include "geoposed/core/session_reader.hpp"

using namespace geoposed;
namespace fs = std::filesystem;

namespace {

constexpr std::array<StreamId, 6> kStreams = {StreamId::kImu0, StreamId::kMag0,
                                              StreamId::kPps0, StreamId::kCam0,
                                              StreamId::kGnss0, StreamId::kGroundTruth};

constexpr const char* kYaml = R"(format: geoposed-session
version: 1
origin: {latitude_deg: 47.07, longitude_deg: 15.44, height_m: 353.8}
cam0:
  camera_model: pinhole
  intrinsics: [400, 400, 320, 240]
  distortion_model: radtan
  distortion_coeffs: [0, 0, 0, 0]
  resolution: [640, 480]
  T_cam_imu: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
  timeshift_cam_imu: 0.0
  rate_hz: 20
imu0:
  update_rate: 200.0
  gyroscope_noise_density: 1.7e-4
  gyroscope_random_walk: 2.0e-5
  accelerometer_noise_density: 2.0e-3
  accelerometer_random_walk: 3.0e-4
gnss0: {p_imu_antenna: [0, 0, 0.05]}
mag0: {declination_deg: 4.5}
)";

/// One session folder per stream, below a private temporary directory.
struct Sessions {
  fs::path root;
  Sessions() {
    root = fuzz_scratch_dir("fuzz-session");
    for (StreamId id : kStreams) {
      const fs::path dir = root / folder_name(id);
      fs::create_directories(dir / folder_name(id));
      std::ofstream(dir / "session.yaml") << kYaml;
    }
  }
  ~Sessions() {
    std::error_code ec;
    fs::remove_all(root, ec);
  }
  fs::path session(StreamId id) const { return root / folder_name(id); }
  fs::path data_file(StreamId id) const {
    return session(id) / folder_name(id) / data_file_name(id);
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
  static const Sessions sessions;
  if (size == 0) return 0;
  const StreamId id = kStreams[data[0] % kStreams.size()];
  const std::string_view text(reinterpret_cast<const char*>(data + 1), size - 1);
  {
    std::ofstream out(sessions.data_file(id), std::ios::binary | std::ios::trunc);
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
  }
  const SessionLayout layout = open_session(sessions.session(id));
  FUZZ_CHECK(layout.has(id));
  SessionReader reader(layout);
  bool first = true;
  TimestampNs last = 0;
  while (const auto s = reader.next()) {
    const TimestampNs t = timestamp_of(*s);
    FUZZ_CHECK(first || t >= last);
    first = false;
    last = t;
  }
  const StreamStats& st = reader.stats(id);
  FUZZ_CHECK(st.samples + st.skipped == data_rows(text));
  return 0;
}
