#pragma once
// For the --plots tests: whether a file is a complete PNG, and whether the plot script's
// interpreter has matplotlib (tests skip with the reason when it has not).

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "run.hpp"

namespace geoposed::bench::testing {

/// The PNG signature, an IHDR chunk first with a non-zero size, an IEND chunk last.
inline bool is_valid_png(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  const std::string b((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (b.size() < 8 + 25 + 12) return false;
  if (b.compare(0, 8, "\x89PNG\r\n\x1a\n") != 0) return false;
  if (b.compare(12, 4, "IHDR") != 0) return false;
  auto be32 = [&](std::size_t at) {
    return (static_cast<unsigned>(static_cast<unsigned char>(b[at])) << 24) |
           (static_cast<unsigned>(static_cast<unsigned char>(b[at + 1])) << 16) |
           (static_cast<unsigned>(static_cast<unsigned char>(b[at + 2])) << 8) |
           static_cast<unsigned>(static_cast<unsigned char>(b[at + 3]));
  };
  const unsigned width = be32(16), height = be32(20);
  return width > 0 && height > 0 && b.compare(b.size() - 8, 4, "IEND") == 0;
}

/// Empty when /usr/bin/python3 imports matplotlib and numpy, else why not.
inline std::string matplotlib_missing() {
  const auto r = geoposed::testing::run({"/usr/bin/python3", "-c", "import matplotlib, numpy"});
  if (r.exit_code == 0) return "";
  return "/usr/bin/python3 with matplotlib and numpy is not available (scripts/setup installs "
         "python3-matplotlib python3-numpy): " +
         r.err;
}

}  // namespace geoposed::bench::testing
