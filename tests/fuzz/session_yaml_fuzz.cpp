// Fuzz harness: a session's session.yaml (calibration, origin; the format and version
// keys), as open_session reads it for `session info`, replay and bench.
//
// Invariant: any text either opens or is rejected with an InputError naming
// session.yaml; no other exception, no crash. An accepted origin is finite and in range.

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "fuzz_target.hpp"
#include "geoposed/core/error.hpp"
#include "geoposed/core/session.hpp"

using namespace geoposed;
namespace fs = std::filesystem;

namespace {

/// A session folder with one IMU row (so that an imu0 block is needed), made once.
struct Session {
  fs::path root;
  Session() {
    root = fuzz_scratch_dir("fuzz-yaml");
    fs::create_directories(root / "imu0");
    std::ofstream(root / "imu0" / "data.csv") << "1000,0,0,0,0,0,9.81\n";
  }
  ~Session() {
    std::error_code ec;
    fs::remove_all(root, ec);
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const Session session;
  {
    std::ofstream out(session.root / "session.yaml", std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    const SessionLayout layout = open_session(session.root);
    if (const auto& o = layout.metadata.origin) {
      FUZZ_CHECK(std::isfinite(o->latitude_deg) && std::abs(o->latitude_deg) <= 90);
      FUZZ_CHECK(std::isfinite(o->longitude_deg) && std::abs(o->longitude_deg) <= 180);
      FUZZ_CHECK(std::isfinite(o->height_m));
    }
  } catch (const InputError& e) {
    FUZZ_CHECK(!e.file().empty());
  }
  return 0;
}
