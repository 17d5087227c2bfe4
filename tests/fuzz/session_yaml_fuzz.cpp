// Fuzz harness: a session's session.yaml (calibration, origin; the format and version
// keys), as open_session reads it for `session info`, replay and bench.
//
// In memory: the text goes to read_session_yaml (session.hpp), the function
// open_session hands the file's contents to, for a session whose only stream is imu0
// (so that an imu0 block is needed); no file is written per input. Invariant: any text
// either is read or is rejected with an InputError naming session.yaml; no other
// exception, no crash. An accepted origin is finite and in range; an accepted session
// has the imu0 calibration its stream needs.

#include <cmath>
#include <filesystem>
#include <string>

#include "fuzz_target.hpp"
#include "geoposed/core/error.hpp"
#include "geoposed/core/session.hpp"

using namespace geoposed;
namespace fs = std::filesystem;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const fs::path file = "/session/session.yaml";
  SessionLayout layout;
  layout.root = "/session";
  layout.streams = {StreamId::kImu0};
  layout.stream_dirs[static_cast<int>(StreamId::kImu0)] = "/session/imu0";
  try {
    read_session_yaml(layout, std::string(reinterpret_cast<const char*>(data), size), file);
    FUZZ_CHECK(layout.metadata.calibration.imu0.has_value());
    if (const auto& o = layout.metadata.origin) {
      FUZZ_CHECK(std::isfinite(o->latitude_deg) && std::abs(o->latitude_deg) <= 90);
      FUZZ_CHECK(std::isfinite(o->longitude_deg) && std::abs(o->longitude_deg) <= 180);
      FUZZ_CHECK(std::isfinite(o->height_m));
    }
  } catch (const InputError& e) {
    FUZZ_CHECK(e.file() == file);
  }
  return 0;
}
