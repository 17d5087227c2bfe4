#pragma once
// A TUM trajectory file read for `geoposed bench --estimate/--reference`, with the checks
// a benchmark needs and core's read_tum leaves out: every value finite, timestamps
// strictly increasing (no duplicates, no unsorted rows), at least one pose. Every error
// is an InputError naming the file and the line.

#include <cstddef>
#include <filesystem>
#include <vector>

#include "geoposed/core/pose.hpp"

namespace geoposed::bench {

/// A trajectory as read. Invariants: poses non-empty, t_ns strictly increasing, every
/// number finite, quaternions unit; lines[i] is the 1-based line of poses[i].
struct TumTrajectory {
  std::filesystem::path file;
  std::vector<StampedPose> poses;
  std::vector<std::size_t> lines;
};

/// Reads "timestamp tx ty tz qx qy qz qw" rows ('#' comments and blank lines skipped;
/// fields separated by spaces or tabs). Throws InputError(file, line, why) for: a row
/// without 8 fields, a field that is not a number, NaN or infinity, a zero quaternion, a
/// timestamp not after the previous row's (duplicate or unsorted, naming both lines);
/// InputError(file, why) when the file cannot be opened or holds no pose.
TumTrajectory read_tum_checked(const std::filesystem::path& file);

}  // namespace geoposed::bench
