#pragma once
// A sparse point cloud as an ASCII PLY file: replay's map.ply and refine's points.ply.

#include <Eigen/Core>

#include <filesystem>
#include <string>
#include <vector>

namespace geoposed::pipeline {

/// Writes `points` (x y z per vertex, fixed notation to the micrometre: byte-identical for
/// identical points) with `comment` as the header's comment line. Throws InputError naming
/// the file when it cannot be written.
void write_point_cloud_ply(const std::filesystem::path& file,
                           const std::vector<Eigen::Vector3d>& points, const std::string& comment);

}  // namespace geoposed::pipeline
