#include "geoposed/core/tum.hpp"

#include <fmt/format.h>

#include <fstream>

#include "geoposed/core/error.hpp"
#include "text.hpp"

namespace geoposed {

std::string format_tum_line(const StampedPose& s) {
  const Eigen::Quaterniond& q = s.pose.q;
  return fmt::format("{} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f}", format_seconds(s.t_ns),
                     s.pose.p.x(), s.pose.p.y(), s.pose.p.z(), q.x(), q.y(), q.z(), q.w());
}

void write_tum_header(std::ostream& out, const std::string& header_comment) {
  if (!header_comment.empty()) out << "# " << header_comment << '\n';
  out << "# timestamp tx ty tz qx qy qz qw\n";
}

void write_tum(const std::filesystem::path& file, const std::vector<StampedPose>& poses,
               const std::string& header_comment) {
  std::ofstream out(file, std::ios::binary);
  if (!out) throw InputError(file, "cannot write");
  write_tum_header(out, header_comment);
  for (const StampedPose& p : poses) out << format_tum_line(p) << '\n';
  if (!out) throw InputError(file, "write failed");
}

std::vector<StampedPose> read_tum(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file, "cannot open");
  std::vector<StampedPose> poses;
  std::string line;
  std::size_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string_view row = text::trim(line);
    if (row.empty() || row.front() == '#') continue;
    std::vector<std::string_view> f;
    for (std::string_view part : text::split(row, ' '))
      if (!part.empty()) f.push_back(part);
    if (f.size() != 8)
      throw InputError(file, line_no, "expected 8 fields, got " + std::to_string(f.size()));
    StampedPose s;
    if (!parse_seconds(std::string(f[0]), s.t_ns))
      throw InputError(file, line_no, "bad timestamp '" + std::string(f[0]) + "'");
    double v[7];
    for (int i = 0; i < 7; ++i)
      if (!text::parse_double(f[i + 1], v[i]))
        throw InputError(file, line_no, "field " + std::to_string(i + 2) + " is not a number");
    s.pose.p = {v[0], v[1], v[2]};
    const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
    if (q.norm() < 1e-6) throw InputError(file, line_no, "zero quaternion");
    s.pose.q = q.normalized();
    poses.push_back(s);
  }
  return poses;
}

}  // namespace geoposed
