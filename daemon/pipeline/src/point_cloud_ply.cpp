#include "geoposed/pipeline/point_cloud_ply.hpp"

#include <fmt/format.h>

#include <fstream>

#include "geoposed/core/error.hpp"

namespace geoposed::pipeline {

void write_point_cloud_ply(const std::filesystem::path& file,
                           const std::vector<Eigen::Vector3d>& points, const std::string& comment) {
  std::ofstream out(file, std::ios::binary);
  out << "ply\nformat ascii 1.0\ncomment " << comment << "\nelement vertex " << points.size()
      << "\nproperty double x\nproperty double y\nproperty double z\nend_header\n";
  for (const Eigen::Vector3d& p : points)
    out << fmt::format("{:.6f} {:.6f} {:.6f}\n", p.x(), p.y(), p.z());
  out.close();
  if (!out) throw InputError(file, "write failed");
}

}  // namespace geoposed::pipeline
