#include "geoposed/bench/colmap_model.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <numeric>
#include <sstream>
#include <string>
#include <string_view>

#include "geoposed/core/error.hpp"
#include "text_fields.hpp"
#include "unit_quaternion.hpp"

namespace geoposed::bench {
namespace {

namespace fs = std::filesystem;

struct CameraModel {
  int id;
  const char* name;
  std::size_t params;
};
// COLMAP 3.7's camera models (Debian 12), src/base/camera_models.h.
constexpr CameraModel kModels[] = {
    {0, "SIMPLE_PINHOLE", 3},  {1, "PINHOLE", 4},         {2, "SIMPLE_RADIAL", 4},
    {3, "RADIAL", 5},          {4, "OPENCV", 8},          {5, "OPENCV_FISHEYE", 8},
    {6, "FULL_OPENCV", 12},    {7, "FOV", 5},             {8, "SIMPLE_RADIAL_FISHEYE", 4},
    {9, "RADIAL_FISHEYE", 5},  {10, "THIN_PRISM_FISHEYE", 12}};

std::string known_models() {
  std::string s;
  for (const CameraModel& m : kModels) s += (s.empty() ? "" : ", ") + std::string(m.name);
  return s;
}


template <typename T>
bool parse(std::string_view s, T& out) {
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && ptr == s.data() + s.size();
}

/// camera id -> the line (text) or record (binary) that defines it.
using Cameras = std::map<std::uint64_t, std::size_t>;

Cameras read_cameras_txt(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file, "cannot open (the model's cameras; images.txt needs it)");
  Cameras cams;
  std::string line;
  std::size_t no = 0;
  while (std::getline(in, line)) {
    ++no;
    const auto f = fields_of(line);
    if (f.empty() || f[0].front() == '#') continue;
    std::uint64_t id = 0, w = 0, h = 0;
    if (f.size() < 4 || !parse(f[0], id) || !parse(f[2], w) || !parse(f[3], h))
      throw InputError(file, no, "expected CAMERA_ID MODEL WIDTH HEIGHT PARAMS[]");
    const CameraModel* model = nullptr;
    for (const CameraModel& m : kModels)
      if (f[1] == m.name) model = &m;
    if (!model)
      throw InputError(file, no,
                       "unknown camera model '" + std::string(f[1]) + "' (known: " + known_models() + ")");
    if (f.size() - 4 != model->params)
      throw InputError(file, no,
                       fmt::format("{} has {} parameters, the row {}", model->name, model->params,
                                   f.size() - 4));
    for (std::size_t i = 4; i < f.size(); ++i) {
      double v = 0;
      if (!parse(f[i], v) || !std::isfinite(v))
        throw InputError(file, no, fmt::format("parameter {} '{}' is not a finite number", i - 3, f[i]));
    }
    cams[id] = no;
  }
  return cams;
}

/// Reads binary values with bounds checks; errors name the file, the record and offset.
class BinaryReader {
 public:
  explicit BinaryReader(const fs::path& file) : file_(file) {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw InputError(file, "cannot open");
    std::ostringstream ss;
    ss << in.rdbuf();
    data_ = ss.str();
  }
  template <typename T>
  T get(const std::string& what) {
    T v;
    need(sizeof(T), what);
    std::memcpy(&v, data_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  std::string get_cstring(const std::string& what) {
    const std::size_t end = data_.find('\0', at_);
    if (end == std::string::npos) fail(what + ": no terminating NUL");
    std::string s = data_.substr(at_, end - at_);
    at_ = end + 1;
    return s;
  }
  void skip(std::uint64_t bytes, const std::string& what) {
    if (bytes > data_.size()) fail(what + ": truncated");
    need(static_cast<std::size_t>(bytes), what);
    at_ += static_cast<std::size_t>(bytes);
  }
  std::size_t remaining() const { return data_.size() - at_; }
  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(file_, fmt::format("byte {}: {}", at_, what));
  }

 private:
  void need(std::size_t n, const std::string& what) const {
    if (data_.size() - at_ < n) fail(what + ": truncated");
  }
  fs::path file_;
  std::string data_;
  std::size_t at_ = 0;
};

Cameras read_cameras_bin(const fs::path& file) {
  BinaryReader r(file);
  Cameras cams;
  const auto n = r.get<std::uint64_t>("number of cameras");
  if (n > r.remaining()) r.fail(fmt::format("{} cameras cannot fit in the file", n));
  for (std::uint64_t k = 0; k < n; ++k) {
    const std::string rec = fmt::format("camera record {} of {}", k + 1, n);
    const auto id = r.get<std::uint32_t>(rec);
    const auto model_id = r.get<std::int32_t>(rec);
    r.get<std::uint64_t>(rec);  // width
    r.get<std::uint64_t>(rec);  // height
    const CameraModel* model = nullptr;
    for (const CameraModel& m : kModels)
      if (m.id == model_id) model = &m;
    if (!model)
      r.fail(fmt::format("{}: unknown camera model id {} (known: 0-10: {})", rec, model_id,
                         known_models()));
    r.skip(8 * model->params, rec);
    cams[id] = static_cast<std::size_t>(k + 1);
  }
  return cams;
}

struct Image {
  TimestampNs t_ns;
  Pose T_W_C;
  std::size_t where;  // line or record
};

/// Parses the timestamp from an image name: the stem of its last path component.
bool timestamp_of(const std::string& name, TimestampNs& t) {
  const std::string stem = fs::path(name).stem().string();
  return !stem.empty() && parse(std::string_view(stem), t);
}

/// The camera pose of COLMAP's (q_CW, t_CW); q_CW must not be a zero quaternion.
Pose camera_pose(const Eigen::Quaterniond& q_CW, const double t[3]) {
  Pose T_W_C;
  T_W_C.q = q_CW.conjugate();
  T_W_C.p = -(T_W_C.q * Eigen::Vector3d(t[0], t[1], t[2]));
  return T_W_C;
}

std::vector<Image> read_images_txt(const fs::path& file, const Cameras& cams,
                                   const fs::path& cam_file) {
  std::ifstream in(file);
  if (!in) throw InputError(file, "cannot open");
  std::vector<Image> out;
  std::string line;
  std::size_t no = 0;
  bool points_line_next = false;
  while (std::getline(in, line)) {
    ++no;
    if (points_line_next) {  // POINTS2D[] as (X, Y, POINT3D_ID): may be empty
      points_line_next = false;
      continue;
    }
    const auto f = fields_of(line);
    if (f.empty() || f[0].front() == '#') continue;
    if (f.size() != 10)
      throw InputError(file, no,
                       fmt::format("expected IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME (10 "
                                   "fields), got {}",
                                   f.size()));
    std::uint64_t image_id = 0, camera_id = 0;
    double v[7];
    if (!parse(f[0], image_id)) throw InputError(file, no, "IMAGE_ID is not an integer");
    static const char* const kNames[7] = {"QW", "QX", "QY", "QZ", "TX", "TY", "TZ"};
    for (int i = 0; i < 7; ++i)
      if (!parse(f[i + 1], v[i]) || !std::isfinite(v[i]))
        throw InputError(file, no, fmt::format("{} '{}' is not a finite number", kNames[i], f[i + 1]));
    if (!parse(f[8], camera_id)) throw InputError(file, no, "CAMERA_ID is not an integer");
    if (!cams.count(camera_id))
      throw InputError(file, no,
                       fmt::format("CAMERA_ID {} is not in {}", camera_id, cam_file.string()));
    const auto q_CW = unit_quaternion(v[0], v[1], v[2], v[3]);
    if (!q_CW) throw InputError(file, no, "zero quaternion");
    Image im;
    const std::string name(f[9]);
    if (!timestamp_of(name, im.t_ns))
      throw InputError(file, no,
                       "NAME '" + name +
                           "' does not carry a timestamp: expected <timestamp_ns>.png as in a "
                           "session's cam0/data");
    im.T_W_C = camera_pose(*q_CW, v + 4);
    if (!im.T_W_C.p.allFinite()) throw InputError(file, no, "the camera centre is not finite");
    im.where = no;
    out.push_back(im);
    points_line_next = true;
  }
  return out;
}

std::vector<Image> read_images_bin(const fs::path& file, const Cameras& cams,
                                   const fs::path& cam_file) {
  BinaryReader r(file);
  std::vector<Image> out;
  const auto n = r.get<std::uint64_t>("number of images");
  if (n > r.remaining()) r.fail(fmt::format("{} images cannot fit in the file", n));
  for (std::uint64_t k = 0; k < n; ++k) {
    const std::string rec = fmt::format("image record {} of {}", k + 1, n);
    r.get<std::uint32_t>(rec);  // image id
    double v[7];
    for (double& x : v) {
      x = r.get<double>(rec);
      if (!std::isfinite(x)) r.fail(rec + ": a pose value is not finite");
    }
    const auto camera_id = r.get<std::uint32_t>(rec);
    const std::string name = r.get_cstring(rec);
    const auto points = r.get<std::uint64_t>(rec);
    if (points > r.remaining() / 24) r.fail(rec + ": truncated (its 2D points)");
    r.skip(points * 24, rec);
    if (!cams.count(camera_id))
      r.fail(fmt::format("{}: CAMERA_ID {} is not in {}", rec, camera_id, cam_file.string()));
    const auto q_CW = unit_quaternion(v[0], v[1], v[2], v[3]);
    if (!q_CW) r.fail(rec + ": zero quaternion");
    Image im;
    if (!timestamp_of(name, im.t_ns))
      r.fail(rec + ": NAME '" + name +
             "' does not carry a timestamp: expected <timestamp_ns>.png as in a session's cam0/data");
    im.T_W_C = camera_pose(*q_CW, v + 4);
    if (!im.T_W_C.p.allFinite()) r.fail(rec + ": the camera centre is not finite");
    im.where = static_cast<std::size_t>(k + 1);
    out.push_back(im);
  }
  return out;
}

}  // namespace

TumTrajectory read_colmap_model(const fs::path& dir) {
  if (!fs::is_directory(dir)) throw InputError(dir, "is not a COLMAP model folder");
  const bool text = fs::exists(dir / "images.txt");
  const bool binary = !text && fs::exists(dir / "images.bin");
  if (!text && !binary)
    throw InputError(dir, "no images.txt or images.bin: not a COLMAP sparse model folder "
                          "(cameras, images, points3D .txt or .bin)");
  const fs::path images = dir / (text ? "images.txt" : "images.bin");
  const fs::path cameras = dir / (text ? "cameras.txt" : "cameras.bin");
  if (!fs::exists(cameras)) throw InputError(cameras, "missing (images refer to its cameras)");
  const Cameras cams = text ? read_cameras_txt(cameras) : read_cameras_bin(cameras);
  std::vector<Image> im = text ? read_images_txt(images, cams, cameras)
                               : read_images_bin(images, cams, cameras);
  if (im.empty()) throw InputError(images, "no registered images");
  std::stable_sort(im.begin(), im.end(),
                   [](const Image& a, const Image& b) { return a.t_ns < b.t_ns; });
  TumTrajectory out;
  out.file = images;
  for (std::size_t k = 0; k < im.size(); ++k) {
    if (k > 0 && im[k].t_ns == im[k - 1].t_ns)
      throw InputError(images, im[k].where,
                       fmt::format("{} has the timestamp of {} {}",
                                   text ? "this image" : "this record", text ? "line" : "record",
                                   im[k - 1].where));
    out.poses.push_back({im[k].t_ns, im[k].T_W_C});
    out.lines.push_back(im[k].where);
  }
  return out;
}

}  // namespace geoposed::bench
