#pragma once
// TUM RGB-D trajectory files: "timestamp tx ty tz qx qy qz qw" per line, timestamp in
// seconds with nanosecond precision; lines starting with '#' are comments.

#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

#include "geoposed/core/pose.hpp"

namespace geoposed {

/// Writes one line for a pose (no trailing comment), exact in time, %.9f in position.
std::string format_tum_line(const StampedPose& pose);
/// Writes the comment lines a TUM file starts with: "# header_comment" (when given),
/// then the column names. For writers that add the pose lines one at a time.
void write_tum_header(std::ostream& out, const std::string& header_comment = "");
void write_tum(const std::filesystem::path& file, const std::vector<StampedPose>& poses,
               const std::string& header_comment = "");

/// Reads a TUM file. Throws InputError naming the file and line for a malformed line.
std::vector<StampedPose> read_tum(const std::filesystem::path& file);

}  // namespace geoposed
