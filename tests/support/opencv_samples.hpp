#pragma once
// OpenCV's sample checkerboard views (9x6 inner corners, 640x480), as Debian's opencv-doc
// ships them; scripts/setup installs it, so a test that finds none fails (not skips).

#include <filesystem>
#include <string>
#include <vector>

namespace geoposed::testing {

/// Where opencv-doc puts the sample data.
inline const std::filesystem::path kOpenCvSamplesDir = "/usr/share/doc/opencv-doc/examples/data";

/// left01.jpg .. left14.jpg that exist there, in order (opencv-doc 4.6 has 13: no left10).
inline std::vector<std::filesystem::path> opencv_left_views() {
  std::vector<std::filesystem::path> files;
  for (int i = 1; i <= 14; ++i) {
    const std::filesystem::path p =
        kOpenCvSamplesDir / ((i < 10 ? "left0" : "left") + std::to_string(i) + ".jpg");
    if (std::filesystem::exists(p)) files.push_back(p);
  }
  return files;
}

}  // namespace geoposed::testing
