#include "geoposed/bench/tum_checked.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <string>
#include <string_view>

#include "geoposed/core/error.hpp"
#include "geoposed/core/time.hpp"
#include "text_fields.hpp"
#include "unit_quaternion.hpp"

namespace geoposed::bench {
namespace {

const char* const kColumns[8] = {"timestamp", "tx", "ty", "tz", "qx", "qy", "qz", "qw"};

}  // namespace

TumTrajectory read_tum_checked(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file, "cannot open");
  TumTrajectory out;
  out.file = file;
  std::string line;
  std::size_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const std::vector<std::string_view> f = fields_of(line);
    if (f.empty() || f.front().front() == '#') continue;
    if (f.size() != 8)
      throw InputError(file, line_no,
                       "expected 8 fields (timestamp tx ty tz qx qy qz qw), got " +
                           std::to_string(f.size()));
    double v[8];
    for (int i = 0; i < 8; ++i) {
      const char* end = f[i].data() + f[i].size();
      const auto [ptr, ec] = std::from_chars(f[i].data(), end, v[i]);
      if (ec != std::errc() || ptr != end)
        throw InputError(file, line_no,
                         std::string(kColumns[i]) + " '" + std::string(f[i]) + "' is not a number");
      if (!std::isfinite(v[i]))
        throw InputError(file, line_no,
                         std::string(kColumns[i]) + " is " + std::string(f[i]) + ", not finite");
    }
    StampedPose s;
    // Exact for plain decimals; scientific notation ("1.5e9") goes through the double.
    if (!parse_seconds(std::string(f[0]), s.t_ns)) {
      if (std::abs(v[0]) > 9.0e9)
        throw InputError(file, line_no, "timestamp '" + std::string(f[0]) + "' is out of range");
      s.t_ns = from_seconds(v[0]);
    }
    if (!out.poses.empty() && s.t_ns <= out.poses.back().t_ns)
      throw InputError(file, line_no,
                       std::string("timestamp ") + std::string(f[0]) +
                           (s.t_ns == out.poses.back().t_ns ? " repeats" : " goes back before") +
                           " the timestamp of line " + std::to_string(out.lines.back()) +
                           " (rows must be in strictly increasing time)");
    const auto q = unit_quaternion(v[7], v[4], v[5], v[6]);
    if (!q) throw InputError(file, line_no, "zero quaternion");
    s.pose.p = {v[1], v[2], v[3]};
    s.pose.q = *q;
    out.poses.push_back(s);
    out.lines.push_back(line_no);
  }
  if (in.bad()) throw InputError(file, "read failed");
  if (out.poses.empty()) throw InputError(file, "no poses (empty, or only comments)");
  return out;
}

}  // namespace geoposed::bench
