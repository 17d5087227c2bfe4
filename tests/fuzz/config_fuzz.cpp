// Fuzz harness: the service's configuration file (what `geoposed run --config` and
// `replay --config` read), through the one loader (app::parse_configuration): the
// service/logging sections, the pipeline sections (devices, calibration, origin,
// fusion, slam) and record, each module handed its own.
//
// Invariant: any text either loads or is rejected with an InputError (which names the
// file, and the line where there is one); no other exception, no crash.

#include <string>

#include "fuzz_target.hpp"
#include "geoposed/app/configuration.hpp"
#include "geoposed/core/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::filesystem::path file = "fuzz.yaml";
  try {
    (void)geoposed::app::parse_configuration(text, file);
  } catch (const geoposed::InputError& e) {
    // Kalibr files named by the configuration are read and named in their own errors.
    FUZZ_CHECK(!e.file().empty());
  }
  return 0;
}
