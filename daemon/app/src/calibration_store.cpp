#include "geoposed/app/calibration_store.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <Eigen/Cholesky>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "geoposed/core/error.hpp"

namespace geoposed::app {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

/// Reads `key` of `j` as a finite number, or throws naming the file and the field.
double number(const json& j, const char* key, const fs::path& file) {
  const auto it = j.find(key);
  if (it == j.end()) throw InputError(file, std::string(key) + ": missing");
  if (!it->is_number()) throw InputError(file, std::string(key) + ": not a number");
  const double v = it->get<double>();
  if (!std::isfinite(v)) throw InputError(file, std::string(key) + ": not finite");
  return v;
}

template <int N>
Eigen::Matrix<double, N, 1> numbers(const json& j, const char* key, const fs::path& file) {
  const auto it = j.find(key);
  if (it == j.end()) throw InputError(file, std::string(key) + ": missing");
  if (!it->is_array() || it->size() != N)
    throw InputError(file,
                     std::string(key) + ": expected an array of " + std::to_string(N) + " numbers");
  Eigen::Matrix<double, N, 1> v;
  for (int i = 0; i < N; ++i) {
    const json& x = (*it)[static_cast<std::size_t>(i)];
    if (!x.is_number() || !std::isfinite(x.get<double>()))
      throw InputError(file, std::string(key) + "[" + std::to_string(i) + "]: not a finite number");
    v(i) = x.get<double>();
  }
  return v;
}

bool boolean(const json& j, const char* key, const fs::path& file) {
  const auto it = j.find(key);
  if (it == j.end()) throw InputError(file, std::string(key) + ": missing");
  if (!it->is_boolean()) throw InputError(file, std::string(key) + ": not true or false");
  return it->get<bool>();
}

int whole(const json& j, const char* key, int lo, int hi, const fs::path& file) {
  const auto it = j.find(key);
  if (it == j.end()) throw InputError(file, std::string(key) + ": missing");
  if (!it->is_number_integer()) throw InputError(file, std::string(key) + ": not a whole number");
  const auto v = it->get<std::int64_t>();
  if (v < lo || v > hi)
    throw InputError(file, std::string(key) + ": " + std::to_string(v) + " is out of range " +
                               std::to_string(lo) + ".." + std::to_string(hi));
  return static_cast<int>(v);
}

std::string string(const json& j, const char* key, const fs::path& file) {
  const auto it = j.find(key);
  if (it == j.end()) throw InputError(file, std::string(key) + ": missing");
  if (!it->is_string()) throw InputError(file, std::string(key) + ": not a string");
  return it->get<std::string>();
}

[[noreturn]] void fail_errno(const std::string& what, const fs::path& path) {
  throw std::runtime_error(path.string() + ": " + what + ": " + std::strerror(errno));
}

}  // namespace

std::string to_json(const StoredMagCalibration& s) {
  const fusion::MagCalibration& c = s.calibration;
  json j;
  j["format"] = CalibrationStore::kFormat;
  j["version"] = CalibrationStore::kVersion;
  j["device"] = s.device;
  j["saved_unix_ns"] = s.saved_unix_ns;
  j["hard_iron_uT"] = {c.hard_iron_uT.x(), c.hard_iron_uT.y(), c.hard_iron_uT.z()};
  json cov = json::array();
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) cov.push_back(c.hard_iron_cov(r, k));
  j["hard_iron_cov_uT2"] = cov;
  j["field_norm_uT"] = c.field_norm_uT;
  j["field_inclination_rad"] = c.field_inclination_rad;
  j["residual_rms_uT"] = c.residual_rms_uT;
  j["samples"] = c.samples;
  j["observable_axes"] = c.observable_axes;
  j["field_determined"] = c.field_determined;
  j["converged"] = c.converged;
  // Doubles round-trip exactly: nlohmann writes the shortest representation that reads
  // back to the same value.
  return j.dump(2) + "\n";
}

StoredMagCalibration parse_stored_mag_calibration(const std::string& text, const fs::path& file) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw InputError(file, std::string("not JSON: ") + e.what());
  }
  if (!j.is_object()) throw InputError(file, "not a JSON object");
  const std::string format = string(j, "format", file);
  if (format != CalibrationStore::kFormat)
    throw InputError(file, "format: '" + format + "' is not " + CalibrationStore::kFormat);
  const auto version = j.find("version");
  if (version == j.end() || !version->is_number_integer())
    throw InputError(file, "version: missing or not a whole number");
  if (version->get<std::int64_t>() != CalibrationStore::kVersion)
    throw InputError(file, "version: " + version->dump() + " (this geoposed reads version " +
                               std::to_string(CalibrationStore::kVersion) + ")");
  StoredMagCalibration s;
  s.device = string(j, "device", file);
  const auto saved = j.find("saved_unix_ns");
  if (saved == j.end() || !saved->is_number_integer())
    throw InputError(file, "saved_unix_ns: missing or not a whole number");
  s.saved_unix_ns = saved->get<std::int64_t>();
  fusion::MagCalibration& c = s.calibration;
  c.hard_iron_uT = numbers<3>(j, "hard_iron_uT", file);
  const Eigen::Matrix<double, 9, 1> cov = numbers<9>(j, "hard_iron_cov_uT2", file);
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) c.hard_iron_cov(r, k) = cov(3 * r + k);
  if (!c.hard_iron_cov.isApprox(c.hard_iron_cov.transpose(), 1e-9))
    throw InputError(file, "hard_iron_cov_uT2: not symmetric");
  const Eigen::LLT<Eigen::Matrix3d> llt(c.hard_iron_cov);
  if (llt.info() != Eigen::Success)
    throw InputError(file, "hard_iron_cov_uT2: not positive definite");
  c.field_norm_uT = number(j, "field_norm_uT", file);
  if (!(c.field_norm_uT > 0.0)) throw InputError(file, "field_norm_uT: must be > 0");
  c.field_inclination_rad = number(j, "field_inclination_rad", file);
  if (std::fabs(c.field_inclination_rad) > M_PI / 2)
    throw InputError(file, "field_inclination_rad: beyond +-pi/2");
  c.residual_rms_uT = number(j, "residual_rms_uT", file);
  if (c.residual_rms_uT < 0.0) throw InputError(file, "residual_rms_uT: negative");
  c.samples = whole(j, "samples", 0, 1 << 30, file);
  c.observable_axes = whole(j, "observable_axes", 0, 3, file);
  c.field_determined = boolean(j, "field_determined", file);
  c.converged = boolean(j, "converged", file);
  if (!c.converged)
    throw InputError(file, "converged: false (only a converged calibration is kept)");
  return s;
}

CalibrationStore::CalibrationStore(fs::path directory)
    : directory_(std::move(directory)), file_(directory_ / kFileName) {}

std::optional<StoredMagCalibration> CalibrationStore::load(const std::string& device) const {
  std::error_code ec;
  if (!fs::exists(file_, ec)) return std::nullopt;
  std::ifstream in(file_, std::ios::binary);
  if (!in) throw InputError(file_, "cannot be read");
  std::ostringstream text;
  text << in.rdbuf();
  StoredMagCalibration s = parse_stored_mag_calibration(text.str(), file_);
  if (s.device != device)
    throw InputError(file_, "device: saved for '" + s.device +
                                "', this service's magnetometer is '" + device + "'");
  return s;
}

void CalibrationStore::save(const StoredMagCalibration& stored) const {
  std::error_code ec;
  fs::create_directories(directory_, ec);
  if (ec) throw std::runtime_error(directory_.string() + ": cannot create: " + ec.message());
  const std::string text = to_json(stored);
  fs::path tmp = file_;
  tmp += ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0640);
  if (fd < 0) fail_errno("cannot create", tmp);
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      errno = err;
      fail_errno("cannot write", tmp);
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    ::unlink(tmp.c_str());
    errno = err;
    fail_errno("cannot sync", tmp);
  }
  ::close(fd);
  if (::rename(tmp.c_str(), file_.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    errno = err;
    fail_errno("cannot rename " + tmp.filename().string() + " over it", file_);
  }
  // The rename itself is durable once the directory is synced.
  const int dir = ::open(directory_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir >= 0) {
    ::fsync(dir);
    ::close(dir);
  }
}

std::optional<fs::path> state_directory(const char* env, const std::string& configured) {
  if (env && *env) {
    std::string first(env);
    first = first.substr(0, first.find(':'));
    if (!first.empty()) return fs::path(first);
  }
  if (!configured.empty()) return fs::path(configured);
  return std::nullopt;
}

std::string mag_device_id(const std::string& label, const std::string& device,
                          const std::string& name, const fs::path& sysfs) {
  if (!sysfs.empty()) return label + " sysfs=" + sysfs.string();
  if (!name.empty()) return label + " name=" + name;
  return label + " " + device;
}

}  // namespace geoposed::app
