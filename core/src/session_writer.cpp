#include "geoposed/core/session_writer.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cerrno>
#include <cstring>
#include <optional>

#include "geoposed/core/camchain.hpp"
#include "geoposed/core/error.hpp"

namespace geoposed {
namespace fs = std::filesystem;

namespace {

const char* header(StreamId id) {
  switch (id) {
    case StreamId::kImu0:
      return "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
             "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]";
    case StreamId::kMag0:
      return "#timestamp [ns],m_x [uT],m_y [uT],m_z [uT]";
    case StreamId::kPps0:
      return "#timestamp [ns]";
    case StreamId::kCam0:
      return "#timestamp [ns],filename";
    case StreamId::kGroundTruth:
      return "#timestamp [ns], p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], "
             "q_RS_y [], q_RS_z [], v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], "
             "b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], b_w_RS_S_z [rad s^-1], "
             "b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]";
    case StreamId::kGnss0:
      return nullptr;  // raw lines, no header
  }
  return nullptr;
}

// fmt's "{}" prints a double in the shortest form that reads back exactly.
std::string vec(const Eigen::Vector3d& v) { return fmt::format("{},{},{}", v.x(), v.y(), v.z()); }

}  // namespace

std::string session_yaml(const SessionMetadata& m) {
  std::string y = "format: geoposed-session\nversion: 1\n";
  if (!m.name.empty()) y += fmt::format("name: \"{}\"\n", m.name);
  if (m.origin)
    y += fmt::format("origin:\n  latitude_deg: {}\n  longitude_deg: {}\n  height_m: {}\n",
                     m.origin->latitude_deg, m.origin->longitude_deg, m.origin->height_m);
  const SessionCalibration& c = m.calibration;
  if (c.cam0) {
    y += "cam0:\n" + kalibr_camera_fields(*c.cam0);
    y += fmt::format("  rate_hz: {}\n", c.cam0->rate_hz);
  }
  if (c.imu0) {
    const ImuNoiseModel& n = *c.imu0;
    y += fmt::format(
        "imu0:\n  update_rate: {}\n  gyroscope_noise_density: {}\n  gyroscope_random_walk: {}\n"
        "  accelerometer_noise_density: {}\n  accelerometer_random_walk: {}\n",
        n.update_rate_hz, n.gyroscope_noise_density, n.gyroscope_random_walk,
        n.accelerometer_noise_density, n.accelerometer_random_walk);
    if (n.gyroscope_bias_sigma)
      y += fmt::format("  gyroscope_bias_sigma: {}\n", *n.gyroscope_bias_sigma);
    if (n.accelerometer_bias_sigma)
      y += fmt::format("  accelerometer_bias_sigma: {}\n", *n.accelerometer_bias_sigma);
  }
  if (c.gnss0) {
    const Eigen::Vector3d& p = c.gnss0->p_imu_antenna;
    y += fmt::format("gnss0:\n  p_imu_antenna: [{}, {}, {}]\n", p.x(), p.y(), p.z());
  }
  if (c.mag0) {
    y += "mag0:";
    std::string keys;
    if (c.mag0->declination_deg)
      keys += fmt::format("\n  declination_deg: {}", *c.mag0->declination_deg);
    if (c.mag0->hard_iron_sigma_uT)
      keys += fmt::format("\n  hard_iron_sigma_uT: {}", *c.mag0->hard_iron_sigma_uT);
    y += keys.empty() ? std::string(" {}\n") : keys + "\n";
  }
  return y;
}

namespace {
std::string reason(int err) {
  return err != 0 ? std::string(": ") + std::strerror(err) : std::string();
}
}  // namespace

void write_file_atomically(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(tmp, "cannot create" + reason(errno));
    errno = 0;
    out << text;
    out.flush();
    if (!out) throw InputError(tmp, "write failed" + reason(errno));
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw InputError(path, "cannot rename " + tmp.filename().string() + " into place: " +
                                     ec.message());
}

SessionWriter::SessionWriter(const fs::path& dir, const SessionMetadata& metadata) : dir_(dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw InputError(dir, "cannot create directory: " + ec.message());
  write_file_atomically(dir / "session.yaml", session_yaml(metadata));
}

void SessionWriter::rewrite_metadata(const SessionMetadata& metadata) {
  write_file_atomically(dir_ / "session.yaml", session_yaml(metadata));
}

void SessionWriter::check(StreamId id, int errno_at) {
  const auto& file = files_[static_cast<int>(id)];
  if (file && !*file)
    throw InputError(dir_ / folder_name(id) / data_file_name(id), "write failed" + reason(errno_at));
}

void SessionWriter::flush() {
  if (closed_) throw InputError(dir_, "session writer already closed");
  for (StreamId id : kAllStreams) {
    auto& file = files_[static_cast<int>(id)];
    if (!file) continue;
    errno = 0;
    file->flush();
    check(id, errno);
  }
}

SessionWriter::~SessionWriter() {
  try {
    close();
  } catch (...) {
  }
}

std::ofstream& SessionWriter::stream(StreamId id) {
  if (closed_) throw InputError(dir_, "session writer already closed");
  auto& file = files_[static_cast<int>(id)];
  if (!file) {
    // The folder appears with its data file in it (made as .<name>.tmp, renamed): a
    // reader, or a writer killed at any moment, never sees a stream folder without it.
    const fs::path folder = dir_ / folder_name(id);
    const fs::path path = folder / data_file_name(id);
    std::error_code ec;
    if (fs::is_directory(folder, ec)) {
      errno = 0;
      file = std::make_unique<std::ofstream>(path, std::ios::binary);
      if (!*file) throw InputError(path, "cannot write" + reason(errno));
    } else {
      const fs::path tmp = dir_ / ("." + std::string(folder_name(id)) + ".tmp");
      fs::remove_all(tmp, ec);
      fs::create_directories(tmp, ec);
      if (!ec && id == StreamId::kCam0) fs::create_directories(tmp / "data", ec);
      if (ec) throw InputError(tmp, "cannot create directory: " + ec.message());
      errno = 0;
      file = std::make_unique<std::ofstream>(tmp / data_file_name(id), std::ios::binary);
      if (!*file) throw InputError(tmp / data_file_name(id), "cannot write" + reason(errno));
      fs::rename(tmp, folder, ec);
      if (ec) throw InputError(folder, "cannot rename " + tmp.filename().string() +
                                           " into place: " + ec.message());
    }
    if (id == StreamId::kCam0) {
      fs::create_directories(folder / "data", ec);
      if (ec) throw InputError(folder / "data", "cannot create directory: " + ec.message());
    }
    if (const char* h = header(id)) *file << h << '\n';
  }
  // A buffer the stream could not hand to the kernel (disk full) fails the stream.
  if (!*file) check(id, errno);
  return *file;
}

void SessionWriter::write(const ImuSample& s) {
  stream(StreamId::kImu0) << s.t_ns << ',' << vec(s.w_B) << ',' << vec(s.a_B) << '\n';
}

void SessionWriter::write(const MagSample& s) {
  stream(StreamId::kMag0) << s.t_ns << ',' << vec(s.m_B) << '\n';
}

namespace {
std::string image_name(const CameraFrame& frame) { return std::to_string(frame.t_ns) + ".png"; }
}  // namespace

fs::path SessionWriter::camera_image_path(const CameraFrame& frame) {
  stream(StreamId::kCam0);  // creates cam0/ and cam0/data/ with the first frame
  return dir_ / "cam0" / "data" / image_name(frame);
}

void SessionWriter::write(const CameraFrame& frame) {
  stream(StreamId::kCam0) << frame.t_ns << ',' << image_name(frame) << '\n';
}

void SessionWriter::write(const NmeaSentence& s) {
  stream(StreamId::kGnss0) << s.rx_ns << ' ' << s.text << '\n';
}

void SessionWriter::write(const PpsEdge& s) { stream(StreamId::kPps0) << s.t_ns << '\n'; }

void SessionWriter::write(const GroundTruthState& s) {
  std::ofstream& out = stream(StreamId::kGroundTruth);
  out << s.t_ns << ',' << vec(s.p_WB) << ','
      << fmt::format("{},{},{},{}", s.q_WB.w(), s.q_WB.x(), s.q_WB.y(), s.q_WB.z());
  // Optional columns are positional: biases are only written after a velocity.
  if (s.v_WB) {
    out << ',' << vec(*s.v_WB);
    if (s.b_g && s.b_a) out << ',' << vec(*s.b_g) << ',' << vec(*s.b_a);
  }
  out << '\n';
}

void SessionWriter::close() {
  if (closed_) return;
  closed_ = true;
  // Every file is closed; the first that failed is reported.
  std::optional<InputError> first;
  for (StreamId id : kAllStreams) {
    auto& file = files_[static_cast<int>(id)];
    if (!file) continue;
    errno = 0;
    file->flush();
    const bool ok = static_cast<bool>(*file);
    const int err = errno;
    file.reset();
    if (!ok && !first)
      first.emplace(dir_ / folder_name(id) / data_file_name(id), "write failed" + reason(err));
  }
  if (first) throw *first;
}

}  // namespace geoposed
