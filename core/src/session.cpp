#include "geoposed/core/session.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <tuple>
#include <type_traits>

#include "geoposed/core/error.hpp"
#include "geoposed/core/yaml.hpp"

namespace geoposed {
namespace fs = std::filesystem;

const char* folder_name(StreamId id) {
  switch (id) {
    case StreamId::kImu0:
      return "imu0";
    case StreamId::kMag0:
      return "mag0";
    case StreamId::kGnss0:
      return "gnss0";
    case StreamId::kPps0:
      return "pps0";
    case StreamId::kCam0:
      return "cam0";
    case StreamId::kGroundTruth:
      return "state_groundtruth_estimate0";
  }
  return "";
}

const char* data_file_name(StreamId id) { return id == StreamId::kGnss0 ? "nmea.txt" : "data.csv"; }

namespace {

/// A 4x4 rigid transform: Kalibr's four rows of four, or OpenCV's {rows, cols, data}.
Eigen::Isometry3d matrix4(const YamlDoc& f, const YAML::Node& n, const std::string& where) {
  std::vector<double> v;
  if (n.IsMap()) {  // OpenCV / EuRoC style: {rows: 4, cols: 4, data: [...]}
    v = f.numbers(f.require(n, where, "data"), where + ".data", 16);
  } else if (n.IsSequence()) {  // Kalibr style: four rows of four
    if (n.size() != 4) f.fail(n, where, "expected a 4x4 matrix (four rows)");
    for (const auto& row : n) {
      const auto r = f.numbers(row, where, 4);
      v.insert(v.end(), r.begin(), r.end());
    }
  } else {
    f.fail(n, where, "expected a 4x4 matrix");
  }
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) M(r, c) = v[4 * r + c];
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-4 ||
      std::abs(R.determinant() - 1.0) > 1e-4 || M.row(3) != Eigen::RowVector4d(0, 0, 0, 1))
    f.fail(n, where, "not a rigid transform (rotation not orthonormal, or last row not 0 0 0 1)");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  // Re-orthonormalise the rotation to double precision.
  T.linear() = Eigen::Quaterniond(R).normalized().toRotationMatrix();
  T.translation() = M.topRightCorner<3, 1>();
  return T;
}

double optional_number(const YamlDoc& f, const YAML::Node& parent, const std::string& key,
                       const std::string& where, double fallback) {
  const YAML::Node n = parent[key];
  return n ? f.number(n, where + "." + key) : fallback;
}

CameraCalibration read_camera(const YamlDoc& f, const YAML::Node& cam, const std::string& w,
                              bool euroc, std::vector<std::string>& notes) {
  f.mapping(cam, w);
  CameraCalibration c;
  if (cam["camera_model"]) c.camera_model = f.string(cam["camera_model"], w + ".camera_model");
  if (c.camera_model != "pinhole")
    f.fail(cam["camera_model"], w + ".camera_model",
           "only 'pinhole' is supported, got '" + c.camera_model + "'");
  const auto k = f.numbers(f.require(cam, w, "intrinsics"), w + ".intrinsics", 4);
  c.fu = k[0], c.fv = k[1], c.pu = k[2], c.pv = k[3];
  if (cam["distortion_model"]) {
    const auto name = f.string(cam["distortion_model"], w + ".distortion_model");
    const auto model = parse_distortion_model(name);
    if (!model)
      f.fail(cam["distortion_model"], w + ".distortion_model",
             "unknown model '" + name + "' (radtan, equidistant, none)");
    c.distortion_model = *model;
  }
  const std::string coeff_key = euroc ? "distortion_coefficients" : "distortion_coeffs";
  if (c.distortion_model != DistortionModel::kNone)
    c.distortion_coeffs = f.numbers(f.require(cam, w, coeff_key), w + "." + coeff_key, 4);
  const auto res = f.numbers(f.require(cam, w, "resolution"), w + ".resolution", 2);
  const auto size = image_size(res[0], res[1]);
  if (!size)
    f.fail(cam["resolution"], w + ".resolution",
           "must be two whole numbers from 1 to " + std::to_string(kMaxImageSide));
  std::tie(c.width, c.height) = *size;
  if (c.fu <= 0 || c.fv <= 0) f.fail(cam["intrinsics"], w + ".intrinsics", "focal lengths must be > 0");
  if (!euroc) {
    c.T_cam_imu = matrix4(f, f.require(cam, w, "T_cam_imu"), w + ".T_cam_imu");
    c.timeshift_cam_imu_s = optional_number(f, cam, "timeshift_cam_imu", w, 0.0);
    c.rate_hz = optional_number(f, cam, "rate_hz", w, 0.0);
    f.check_keys(cam,
                 w,
                 {"camera_model", "intrinsics", "distortion_model", "distortion_coeffs",
                  "resolution", "T_cam_imu", "timeshift_cam_imu", "rate_hz", "cam_overlaps",
                  "rostopic"},
                 UnknownKeys::kNote, &notes);
  } else {
    c.rate_hz = optional_number(f, cam, "rate_hz", w, 0.0);
  }
  return c;
}

ImuNoiseModel read_imu(const YamlDoc& f, const YAML::Node& imu, const std::string& w, bool euroc,
                       std::vector<std::string>& notes) {
  f.mapping(imu, w);
  ImuNoiseModel m;
  const auto req = [&](const char* key) {
    return f.number(f.require(imu, w, key), w + "." + key);
  };
  m.gyroscope_noise_density = req("gyroscope_noise_density");
  m.gyroscope_random_walk = req("gyroscope_random_walk");
  m.accelerometer_noise_density = req("accelerometer_noise_density");
  m.accelerometer_random_walk = req("accelerometer_random_walk");
  m.update_rate_hz = optional_number(f, imu, euroc ? "rate_hz" : "update_rate", w, 0.0);
  // The device's declared bias spread (core/calibration.hpp).
  if (imu["gyroscope_bias_sigma"])
    m.gyroscope_bias_sigma = f.number(imu["gyroscope_bias_sigma"], w + ".gyroscope_bias_sigma",
                                      ImuNoiseModel::kGyroBiasSigmaMin, ImuNoiseModel::kGyroBiasSigmaMax);
  if (imu["accelerometer_bias_sigma"])
    m.accelerometer_bias_sigma =
        f.number(imu["accelerometer_bias_sigma"], w + ".accelerometer_bias_sigma",
                 ImuNoiseModel::kAccelBiasSigmaMin, ImuNoiseModel::kAccelBiasSigmaMax);
  if (!euroc)
    f.check_keys(imu, w,
                 {"update_rate", "gyroscope_noise_density", "gyroscope_random_walk",
                  "accelerometer_noise_density", "accelerometer_random_walk",
                  "gyroscope_bias_sigma", "accelerometer_bias_sigma", "rostopic", "T_i_b", "model",
                  "time_offset"},
                 UnknownKeys::kNote, &notes);
  return m;
}

/// The stream folders present, in SESSION/ first, then in SESSION/mav0/. A stream folder
/// must hold its data file, readable: a folder without one is an error (the stream
/// would otherwise be missing without a word).
void find_streams(SessionLayout& layout) {
  for (StreamId id : kAllStreams) {
    for (const fs::path& base : {layout.root, layout.root / "mav0"}) {
      const fs::path dir = base / folder_name(id);
      if (!fs::is_directory(dir)) continue;
      const fs::path file = dir / data_file_name(id);
      if (!fs::is_regular_file(file))
        throw InputError(file, std::string("missing: the stream folder ") + folder_name(id) +
                                   "/ exists without its data file");
      if (!std::ifstream(file)) throw InputError(file, "cannot be read");
      layout.stream_dirs[static_cast<int>(id)] = dir;
      layout.streams.push_back(id);
      break;
    }
  }
}

void read_session_yaml(SessionLayout& layout, const YamlDoc& f) {
  const fs::path& path = f.file();
  const YAML::Node& root = f.root();
  f.mapping(root, "");
  const auto format = f.string(f.require(root, "", "format"), "format");
  if (format != "geoposed-session")
    f.fail(root["format"], "format", "must be 'geoposed-session', got '" + format + "'");
  const auto version = f.whole(f.require(root, "", "version"), "version");
  if (version != 1)
    f.fail(root["version"], "version", "unsupported version " + std::to_string(version));
  f.check_keys(root, "", {"format", "version", "name", "origin", "cam0", "imu0", "gnss0", "mag0"},
               UnknownKeys::kNote, &layout.notes);

  SessionMetadata& meta = layout.metadata;
  if (root["name"]) meta.name = f.string(root["name"], "name");
  if (const YAML::Node o = root["origin"]) {
    Geodetic g;
    g.latitude_deg = f.number(f.require(o, "origin", "latitude_deg"), "origin.latitude_deg", -90, 90);
    g.longitude_deg =
        f.number(f.require(o, "origin", "longitude_deg"), "origin.longitude_deg", -180, 180);
    g.height_m = f.number(f.require(o, "origin", "height_m"), "origin.height_m");
    meta.origin = g;
  }
  SessionCalibration& cal = meta.calibration;
  if (const YAML::Node n = root["cam0"]) cal.cam0 = read_camera(f, n, "cam0", false, layout.notes);
  if (const YAML::Node n = root["imu0"]) cal.imu0 = read_imu(f, n, "imu0", false, layout.notes);
  if (const YAML::Node n = root["gnss0"]) {
    const auto v = f.numbers(f.require(n, "gnss0", "p_imu_antenna"), "gnss0.p_imu_antenna", 3);
    cal.gnss0 = GnssCalibration{Eigen::Vector3d(v[0], v[1], v[2])};
  }
  if (const YAML::Node n = root["mag0"]) {
    MagCalibration m;
    if (n.IsMap() && n["declination_deg"])
      m.declination_deg = f.number(n["declination_deg"], "mag0.declination_deg", -180, 180);
    if (n.IsMap() && n["hard_iron_sigma_uT"])
      m.hard_iron_sigma_uT = f.number(n["hard_iron_sigma_uT"], "mag0.hard_iron_sigma_uT", 1e-3, 1e3);
    cal.mag0 = m;
  }

  // A present stream needs its calibration block; ground truth needs the origin.
  const auto need = [&](StreamId id, bool present) {
    if (layout.has(id) && !present)
      throw InputError(path, std::string(folder_name(id)) + ": missing: the stream " +
                                 layout.stream_dir(id).string() + " is present");
  };
  need(StreamId::kCam0, cal.cam0.has_value());
  need(StreamId::kImu0, cal.imu0.has_value());
  need(StreamId::kGnss0, cal.gnss0.has_value());
  need(StreamId::kMag0, cal.mag0.has_value());
  if (layout.has(StreamId::kGroundTruth) && !meta.origin)
    throw InputError(path, "origin: missing: required when ground truth (" +
                               layout.data_file(StreamId::kGroundTruth).string() + ") exists");
}

/// Plain EuRoC: calibration from mav0/<sensor>/sensor.yaml; T_cam_imu from the T_BS pair.
void read_euroc_sensors(SessionLayout& layout) {
  SessionCalibration& cal = layout.metadata.calibration;
  layout.metadata.name = layout.root.filename().string();
  Eigen::Isometry3d T_B_imu = Eigen::Isometry3d::Identity();
  if (layout.has(StreamId::kImu0)) {
    const YamlDoc f = YamlDoc::load(layout.stream_dir(StreamId::kImu0) / "sensor.yaml");
    cal.imu0 = read_imu(f, f.root(), "imu0", true, layout.notes);
    T_B_imu = matrix4(f, f.require(f.root(), "", "T_BS"), "T_BS");
  }
  if (layout.has(StreamId::kCam0)) {
    const YamlDoc f = YamlDoc::load(layout.stream_dir(StreamId::kCam0) / "sensor.yaml");
    CameraCalibration c = read_camera(f, f.root(), "cam0", true, layout.notes);
    const Eigen::Isometry3d T_B_cam = matrix4(f, f.require(f.root(), "", "T_BS"), "T_BS");
    c.T_cam_imu = T_B_cam.inverse() * T_B_imu;
    cal.cam0 = c;
  }
  for (StreamId id : {StreamId::kGnss0, StreamId::kMag0})
    if (layout.has(id))
      throw InputError(layout.root, std::string("plain EuRoC folder has a ") + folder_name(id) +
                                        " stream but no session.yaml to calibrate it");
}

}  // namespace

void read_session_yaml(SessionLayout& layout, const std::string& text, const fs::path& file) {
  read_session_yaml(layout, YamlDoc::parse(text, file));
}

SessionLayout open_session(const fs::path& dir) {
  if (!fs::is_directory(dir)) throw InputError(dir, "not a directory");
  SessionLayout layout;
  layout.root = dir;
  find_streams(layout);
  const fs::path yaml = dir / "session.yaml";
  if (fs::is_regular_file(yaml)) {
    read_session_yaml(layout, YamlDoc::load(yaml));
  } else if (fs::is_directory(dir / "mav0")) {
    layout.plain_euroc = true;
    read_euroc_sensors(layout);
  } else {
    throw InputError(yaml, "missing (and no mav0/ folder: not a session)");
  }
  return layout;
}

}  // namespace geoposed
