#include "geoposed/pipeline/pipeline_config.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <functional>
#include <numbers>
#include <set>
#include <tuple>

#include "geoposed/core/error.hpp"
#include "geoposed/core/yaml.hpp"

namespace geoposed::pipeline {
namespace fs = std::filesystem;
namespace {

Eigen::Isometry3d rigid4x4(const YamlDoc& d, const YAML::Node& n, const std::string& key) {
  if (!n.IsSequence() || n.size() != 4) d.fail(n, key, "expected a 4x4 matrix (four rows)");
  Eigen::Matrix4d M;
  int r = 0;
  for (const auto& row : n) {
    const auto v = d.numbers(row, key, 4);
    for (int c = 0; c < 4; ++c) M(r, c) = v[static_cast<std::size_t>(c)];
    ++r;
  }
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-4 ||
      std::abs(R.determinant() - 1.0) > 1e-4 || M.row(3) != Eigen::RowVector4d(0, 0, 0, 1))
    d.fail(n, key + ": not a rigid transform (rotation not orthonormal, or last row not 0 0 0 1)");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(R).normalized().toRotationMatrix();
  T.translation() = M.topRightCorner<3, 1>();
  return T;
}

CameraCalibration read_camera(const YamlDoc& d, const YAML::Node& cam, const std::string& w,
                              UnknownKeys unknown) {
  CameraCalibration c;
  bool have_intrinsics = false, have_resolution = false, have_T = false, have_coeffs = false;
  d.each(cam, w,
         {"camera_model", "intrinsics", "distortion_model", "distortion_coeffs", "resolution",
          "T_cam_imu", "timeshift_cam_imu", "rate_hz", "cam_overlaps", "rostopic", "T_cn_cnm1",
          "line_delay"},
         [&](const std::string& key, const YAML::Node& v) {
           const std::string k = w + "." + key;
           if (key == "camera_model") {
             c.camera_model = d.string(v, k);
             if (c.camera_model != "pinhole")
               d.fail(v, k + ": only 'pinhole' is supported, got '" + c.camera_model + "'");
           } else if (key == "intrinsics") {
             const auto i = d.numbers(v, k, 4);
             c.fu = i[0], c.fv = i[1], c.pu = i[2], c.pv = i[3];
             if (!(c.fu > 0 && c.fv > 0)) d.fail(v, k + ": focal lengths must be > 0");
             have_intrinsics = true;
           } else if (key == "distortion_model") {
             const std::string name = d.string(v, k);
             const auto m = parse_distortion_model(name);
             if (!m) d.fail(v, k + ": unknown model '" + name + "' (radtan, equidistant, none)");
             c.distortion_model = *m;
           } else if (key == "distortion_coeffs") {
             c.distortion_coeffs = d.numbers(v, k);
             have_coeffs = true;
           } else if (key == "resolution") {
             const auto r = d.numbers(v, k, 2);
             const auto size = image_size(r[0], r[1]);
             if (!size)
               d.fail(v, k + ": must be two whole numbers from 1 to " +
                             std::to_string(kMaxImageSide));
             std::tie(c.width, c.height) = *size;
             have_resolution = true;
           } else if (key == "T_cam_imu") {
             c.T_cam_imu = rigid4x4(d, v, k);
             have_T = true;
           } else if (key == "timeshift_cam_imu") {
             c.timeshift_cam_imu_s = d.number(v, k);
           } else if (key == "rate_hz") {
             c.rate_hz = d.positive(v, k);
           }  // cam_overlaps, rostopic, T_cn_cnm1, line_delay: Kalibr's, not needed here
         },
         unknown);
  if (!have_intrinsics) d.fail(cam, w + ".intrinsics", "missing");
  if (!have_resolution) d.fail(cam, w + ".resolution", "missing");
  if (!have_T) d.fail(cam, w + ".T_cam_imu", "missing");
  if (c.distortion_model == DistortionModel::kNone) {
    if (have_coeffs && !c.distortion_coeffs.empty() &&
        std::any_of(c.distortion_coeffs.begin(), c.distortion_coeffs.end(),
                    [](double x) { return x != 0; }))
      d.fail(cam, w + ".distortion_coeffs: given, but distortion_model is none");
    c.distortion_coeffs.clear();
  } else {
    if (!have_coeffs) d.fail(cam, w + ".distortion_coeffs", "missing");
    if (c.distortion_coeffs.size() != 4)
      d.fail(cam["distortion_coeffs"], w + ".distortion_coeffs: must have 4 numbers for " +
                                           to_string(c.distortion_model) + ", has " +
                                           std::to_string(c.distortion_coeffs.size()));
  }
  return c;
}

ImuNoiseModel read_imu(const YamlDoc& d, const YAML::Node& imu, const std::string& w,
                       UnknownKeys unknown) {
  ImuNoiseModel m;
  std::set<std::string> seen;
  d.each(imu, w,
         {"update_rate", "gyroscope_noise_density", "gyroscope_random_walk",
          "accelerometer_noise_density", "accelerometer_random_walk", "gyroscope_bias_sigma",
          "accelerometer_bias_sigma", "rostopic", "T_i_b", "model", "time_offset"},
         [&](const std::string& key, const YAML::Node& v) {
           const std::string k = w + "." + key;
           if (key == "gyroscope_bias_sigma")
             m.gyroscope_bias_sigma = d.number(v, k, ImuNoiseModel::kGyroBiasSigmaMin,
                                               ImuNoiseModel::kGyroBiasSigmaMax);
           if (key == "accelerometer_bias_sigma")
             m.accelerometer_bias_sigma = d.number(v, k, ImuNoiseModel::kAccelBiasSigmaMin,
                                                   ImuNoiseModel::kAccelBiasSigmaMax);
           if (key == "update_rate") m.update_rate_hz = d.positive(v, k);
           if (key == "gyroscope_noise_density") m.gyroscope_noise_density = d.positive(v, k);
           if (key == "gyroscope_random_walk") m.gyroscope_random_walk = d.positive(v, k);
           if (key == "accelerometer_noise_density")
             m.accelerometer_noise_density = d.positive(v, k);
           if (key == "accelerometer_random_walk") m.accelerometer_random_walk = d.positive(v, k);
           seen.insert(key);
         },
         unknown);
  for (const char* key : {"gyroscope_noise_density", "gyroscope_random_walk",
                          "accelerometer_noise_density", "accelerometer_random_walk"})
    if (!seen.count(key)) d.fail(imu, w + "." + key, "missing");
  return m;
}

GnssCalibration read_gnss(const YamlDoc& d, const YAML::Node& n, const std::string& w) {
  GnssCalibration g;
  bool have = false;
  d.each(n, w, {"p_imu_antenna"}, [&](const std::string& key, const YAML::Node& v) {
    const auto p = d.numbers(v, w + "." + key, 3);
    g.p_imu_antenna = Eigen::Vector3d(p[0], p[1], p[2]);
    have = true;
  });
  if (!have) d.fail(n, w + ".p_imu_antenna", "missing");
  return g;
}

MagCalibration read_mag(const YamlDoc& d, const YAML::Node& n, const std::string& w) {
  MagCalibration m;
  if (n.IsNull()) return m;
  d.each(n, w, {"declination_deg", "hard_iron_sigma_uT"},
         [&](const std::string& key, const YAML::Node& v) {
           if (key == "hard_iron_sigma_uT") {  // as in session.yaml: a calibrated sensor
             m.hard_iron_sigma_uT = d.positive(v, w + "." + key);
             return;
           }
           m.declination_deg = d.number(v, w + "." + key);
           if (std::abs(*m.declination_deg) > 180)
             d.fail(v, w + "." + key + ": must be within ±180");
         });
  return m;
}

fs::path relative_to(const fs::path& config_file, const fs::path& p) {
  if (p.is_absolute()) return p;
  return config_file.parent_path() / p;
}

/// Kalibr camchain.yaml (or camchain-imucam.yaml): the `cam0` block.
CameraCalibration read_camchain(const fs::path& file) {
  const YamlDoc d = YamlDoc::load(file);
  const YAML::Node& root = d.root();
  if (!root.IsMap()) throw InputError(file, "not a Kalibr camchain (no mapping)");
  const YAML::Node cam = root["cam0"];
  if (!cam) d.fail(root, "cam0", "missing (a Kalibr camchain has cam0, cam1, ...)");
  return read_camera(d, cam, "cam0", UnknownKeys::kIgnore);
}

/// Kalibr imu.yaml: `imu0:` as in Kalibr's results, or the flat file Kalibr reads.
ImuNoiseModel read_kalibr_imu(const fs::path& file) {
  const YamlDoc d = YamlDoc::load(file);
  const YAML::Node& root = d.root();
  if (!root.IsMap()) throw InputError(file, "not a Kalibr imu.yaml (no mapping)");
  if (const YAML::Node imu = root["imu0"]) return read_imu(d, imu, "imu0", UnknownKeys::kIgnore);
  return read_imu(d, root, "imu", UnknownKeys::kIgnore);
}

IioDeviceConfig read_iio(const YamlDoc& d, const YAML::Node& n, const std::string& w) {
  IioDeviceConfig c;
  const auto check_device = [&](const YAML::Node& v, const std::string& k) {
    c.device = d.string(v, k);
    if (c.device.rfind("iio:device", 0) != 0 || c.device.size() == 10 ||
        c.device.find_first_not_of("0123456789", 10) != std::string::npos)
      d.fail(v, k + ": '" + c.device + "' is not an IIO device name such as iio:device0");
  };
  if (n.IsScalar()) {
    check_device(n, w);
    return c;
  }
  d.each(n, w, {"device", "name", "sampling_frequency", "buffer_length", "sysfs", "dev"},
         [&](const std::string& key, const YAML::Node& v) {
           const std::string k = w + "." + key;
           if (key == "device") {
             check_device(v, k);
           } else if (key == "name") {
             c.name = d.string(v, k);
             if (c.name.empty()) d.fail(v, k + ": must not be empty");
           } else if (key == "sampling_frequency") {
             c.sampling_frequency_hz = d.positive(v, k);
           } else if (key == "buffer_length") {
             c.buffer_length = static_cast<unsigned>(d.whole(v, k, 2, 65536));
           } else if (key == "sysfs" || key == "dev") {
             const fs::path p = d.string(v, k);
             if (!p.is_absolute()) d.fail(v, k + ": must be an absolute path");
             (key == "sysfs" ? c.sysfs : c.dev) = p;
           }
         });
  const int ways = !c.device.empty() + !c.name.empty() + !c.sysfs.empty();
  if (ways == 0) d.fail(n, w + ": give device (iio:deviceN), name, or sysfs");
  if (ways > 1) d.fail(n, w + ": give only one of device, name and sysfs");
  if (!c.sysfs.empty() && c.dev.empty()) d.fail(n, w + ": sysfs needs dev (the character device)");
  return c;
}

CameraDeviceConfig read_camera_device(const YamlDoc& d, const YAML::Node& n, const std::string& w) {
  CameraDeviceConfig c;
  if (n.IsScalar()) {
    c.device = d.string(n, w);
  } else {
    bool have_w = false, have_h = false;
    d.each(n, w, {"device", "format", "width", "height", "rate_hz", "buffers", "exposure_ms"},
           [&](const std::string& key, const YAML::Node& v) {
             const std::string k = w + "." + key;
             if (key == "device") c.device = d.string(v, k);
             if (key == "format") {
               std::string f = d.string(v, k);
               for (char& ch : f) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
               if (f == "MJPG") f = "MJPEG";
               if (f != "GREY" && f != "YUYV" && f != "MJPEG")
                 d.fail(v, k + ": '" + d.string(v, k) + "' is not GREY, YUYV or MJPEG");
               c.format = f;
             }
             if (key == "width") {
               c.width = static_cast<int>(d.whole(v, k, 1, 16384));
               have_w = true;
             }
             if (key == "height") {
               c.height = static_cast<int>(d.whole(v, k, 1, 16384));
               have_h = true;
             }
             if (key == "rate_hz") c.rate_hz = d.positive(v, k);
             if (key == "buffers") c.buffers = static_cast<unsigned>(d.whole(v, k, 2, 32));
             if (key == "exposure_ms") c.exposure_ms = d.positive(v, k);
           });
    if (have_w != have_h) d.fail(n, w + ": give width and height together");
  }
  if (c.device.empty() || c.device.front() != '/')
    d.fail(n, w + ".device: must be an absolute path such as /dev/video0 or /dev/v4l/by-id/...");
  return c;
}

void read_devices(const YamlDoc& d, const YAML::Node& n, DevicesConfig& out) {
  d.each(n, "devices", {"gnss0", "pps0", "imu0", "mag0", "cam0"},
         [&](const std::string& key, const YAML::Node& v) {
           const std::string w = "devices." + key;
           if (key == "cam0") {
             out.cam0 = read_camera_device(d, v, w);
           } else if (key == "gnss0") {
             GnssDeviceConfig g;
             if (v.IsScalar()) {
               g.device = d.string(v, w);
             } else {
               d.each(v, w, {"device", "baud", "rtscts"},
                      [&](const std::string& k2, const YAML::Node& v2) {
                        const std::string k = w + "." + k2;
                        if (k2 == "device") g.device = d.string(v2, k);
                        if (k2 == "baud") {
                          static const std::set<int> rates = {4800,   9600,   19200,  38400, 57600,
                                                              115200, 230400, 460800, 921600};
                          g.baud = static_cast<int>(d.whole(v2, k, 1, 10'000'000));
                          if (!rates.count(g.baud))
                            d.fail(v2, k + ": " + std::to_string(g.baud) +
                                           " is not a supported rate (4800 ... 921600)");
                        }
                        if (k2 == "rtscts") g.rtscts = d.boolean(v2, k);
                      });
             }
             if (g.device.empty() || g.device.front() != '/')
               d.fail(v, w + ".device: must be an absolute path such as /dev/ttyACM0");
             out.gnss0 = g;
           } else if (key == "pps0") {
             PpsDeviceConfig p;
             bool have_line = false;
             d.each(v, w, {"chip", "line", "active_low"},
                    [&](const std::string& k2, const YAML::Node& v2) {
                      const std::string k = w + "." + k2;
                      if (k2 == "chip") p.chip = d.string(v2, k);
                      if (k2 == "active_low") p.active_low = d.boolean(v2, k);
                      if (k2 == "line") {
                        p.line = static_cast<unsigned>(d.whole(v2, k, 0, 65535));
                        have_line = true;
                      }
                    });
             if (p.chip.empty()) d.fail(v, w + ".chip", "missing");
             if (!have_line) d.fail(v, w + ".line", "missing");
             out.pps0 = p;
           } else {
             (key == "imu0" ? out.imu0 : out.mag0) = read_iio(d, v, w);
           }
         });
  if (out.pps0 && !out.gnss0)
    d.fail(n["pps0"], "devices.pps0: needs devices.gnss0 (PPS marks the receiver's seconds)");
}

void read_calibration(const YamlDoc& d, const YAML::Node& n, SessionCalibration& cal) {
  d.each(n, "calibration", {"camchain", "imu", "cam0", "imu0", "gnss0", "mag0"},
         [&](const std::string& key, const YAML::Node& v) {
           const std::string w = "calibration." + key;
           if (key == "camchain" || key == "imu") {
             const std::string name = d.string(v, w);
             if (name.empty()) d.fail(v, w + ": must name a Kalibr file");
             const fs::path p = relative_to(d.file(), name);
             const char* block = key == "camchain" ? "cam0" : "imu0";
             if (n[block])
               d.fail(v, w + ": calibration." + block + " is given too; give one of them");
             if (key == "camchain")
               cal.cam0 = read_camchain(p);
             else
               cal.imu0 = read_kalibr_imu(p);
           } else if (key == "cam0") {
             cal.cam0 = read_camera(d, v, w, UnknownKeys::kError);
           } else if (key == "imu0") {
             cal.imu0 = read_imu(d, v, w, UnknownKeys::kError);
           } else if (key == "gnss0") {
             cal.gnss0 = read_gnss(d, v, w);
           } else if (key == "mag0") {
             cal.mag0 = read_mag(d, v, w);
           }
         });
}

Geodetic read_origin(const YamlDoc& d, const YAML::Node& n) {
  Geodetic g;
  std::set<std::string> seen;
  d.each(n, "origin", {"latitude_deg", "longitude_deg", "height_m"},
         [&](const std::string& key, const YAML::Node& v) {
           const double x = d.number(v, "origin." + key);
           if (key == "latitude_deg") {
             if (std::abs(x) > 90) d.fail(v, "origin.latitude_deg: must be within ±90");
             g.latitude_deg = x;
           } else if (key == "longitude_deg") {
             if (std::abs(x) > 180) d.fail(v, "origin.longitude_deg: must be within ±180");
             g.longitude_deg = x;
           } else {
             g.height_m = x;
           }
           seen.insert(key);
         });
  for (const char* key : {"latitude_deg", "longitude_deg", "height_m"})
    if (!seen.count(key)) d.fail(n, std::string("origin.") + key, "missing");
  return g;
}

FusionTuning read_fusion(const YamlDoc& d, const YAML::Node& n) {
  FusionTuning t;
  d.each(n, "fusion", {"magnetometer", "gnss", "zupt", "init", "history_s"},
         [&](const std::string& key, const YAML::Node& v) {
           if (key == "history_s") {
             t.history_s = d.positive(v, "fusion.history_s");
           } else if (key == "magnetometer") {
             d.each(v, "fusion.magnetometer",
                    {"enabled", "calibrate", "max_rate_hz", "heading_sigma_deg",
                     "norm_tolerance", "inclination_tolerance_deg", "hard_iron_sigma_uT",
                     "field_from_model", "field_prior", "local_anomaly_uT", "local_anomaly_deg"},
                    [&](const std::string& k, const YAML::Node& x) {
                      const std::string w = "fusion.magnetometer." + k;
                      if (k == "enabled") t.mag_enabled = d.boolean(x, w);
                      if (k == "calibrate") t.mag_calibrate = d.boolean(x, w);
                      if (k == "hard_iron_sigma_uT")  // one key for one fact: the sensor's
                        d.fail(x, w,
                               "moved to calibration.mag0.hard_iron_sigma_uT (whether a "
                               "magnetometer is calibrated is the sensor's calibration, "
                               "not a filter setting)");
                      if (k == "max_rate_hz") t.mag_max_rate_hz = d.positive(x, w);
                      if (k == "heading_sigma_deg") t.mag_heading_sigma_deg = d.positive(x, w);
                      if (k == "norm_tolerance") t.mag_norm_tolerance = d.positive(x, w);
                      if (k == "inclination_tolerance_deg")
                        t.mag_inclination_tolerance_deg = d.positive(x, w);
                      if (k == "field_from_model") t.mag_field_from_model = d.boolean(x, w);
                      if (k == "field_prior") t.mag_field_prior = d.boolean(x, w);
                      if (k == "local_anomaly_uT") t.mag_local_anomaly_uT = d.positive(x, w);
                      if (k == "local_anomaly_deg") t.mag_local_anomaly_deg = d.positive(x, w);
                    });
           } else if (key == "gnss") {
             d.each(v, "fusion.gnss",
                    {"error_correlation_s", "velocity_sigma_mps", "use_velocity",
                     "sigma_scale"},
                    [&](const std::string& k, const YAML::Node& x) {
                      const std::string w = "fusion.gnss." + k;
                      if (k == "error_correlation_s") {
                        const double s = d.number(x, w);
                        if (s < 0) d.fail(x, w + ": must be >= 0");
                        t.gnss_error_correlation_s = s;
                      }
                      if (k == "velocity_sigma_mps") t.gnss_velocity_sigma_mps = d.positive(x, w);
                      if (k == "use_velocity") t.gnss_use_velocity = d.boolean(x, w);
                      if (k == "sigma_scale") t.gnss_sigma_scale = d.positive(x, w);
                    });
           } else if (key == "zupt") {
             d.each(v, "fusion.zupt", {"enabled"}, [&](const std::string& k, const YAML::Node& x) {
               t.zupt_enabled = d.boolean(x, "fusion.zupt." + k);
             });
           } else {
             d.each(v, "fusion.init",
                    {"assume_forward", "gsf_max_sigma_deg", "gsf_yaw_rate_bias_sigma_deg_s",
                     "gsf_yaw_noise_deg_s", "gsf_tilt_bias_gain"},
                    [&](const std::string& k, const YAML::Node& x) {
                      const std::string w = "fusion.init." + k;
                      const auto non_negative = [&] {
                        const double s = d.number(x, w);
                        if (!(s >= 0)) d.fail(x, w + ": must be >= 0");
                        return s;
                      };
                      if (k == "assume_forward") t.init_assume_forward = d.boolean(x, w);
                      if (k == "gsf_max_sigma_deg") t.init_gsf_max_sigma_deg = d.positive(x, w);
                      if (k == "gsf_yaw_rate_bias_sigma_deg_s")
                        t.gsf_yaw_rate_bias_sigma_deg_s = non_negative();
                      if (k == "gsf_yaw_noise_deg_s") t.gsf_yaw_noise_deg_s = d.positive(x, w);
                      if (k == "gsf_tilt_bias_gain") t.gsf_tilt_bias_gain = non_negative();
                    });
           }
         });
  return t;
}

void read_slam(const YamlDoc& d, const YAML::Node& n, double history_s,
               const YAML::Node* history_node, PipelineConfig& pc) {
  constexpr double kDeg = std::numbers::pi / 180.0;
  SlamFeedbackConfig& c = pc.slam_feedback;
  std::optional<YAML::Node> delay_node;
  d.each(n, "slam",
         {"enabled", "queue_frames", "feedback", "feedback_mode", "feedback_delay_s",
          "feedback_period_s", "feedback_sigma_deg", "feedback_sigma_m", "feedback_prior_share"},
         [&](const std::string& key, const YAML::Node& v) {
           const std::string k = "slam." + key;
           if (key == "enabled") {
             pc.slam_enabled = d.boolean(v, k);
           } else if (key == "queue_frames") {
             const double q = d.number(v, k);
             if (!(q >= 1 && q <= 1000) || q != std::floor(q))
               d.fail(v, k + ": must be a whole number from 1 to 1000");
             pc.slam_queue_frames = static_cast<std::size_t>(q);
           } else if (key == "feedback") {
             c.enabled = d.boolean(v, k);
           } else if (key == "feedback_mode") {
             const std::string name = d.string(v, k);
             const auto mode = slam_feedback_mode_from_string(name);
             if (!mode) d.fail(v, k + ": unknown mode '" + name + "' (orientation, pose)");
             c.mode = *mode;
           } else if (key == "feedback_delay_s") {
             c.delay_ns = from_seconds(d.positive(v, k));
             delay_node = v;
           } else if (key == "feedback_period_s") {
             const double p = d.number(v, k);
             if (p < 0) d.fail(v, k + ": must be >= 0");
             c.period_ns = from_seconds(p);
           } else if (key == "feedback_sigma_deg") {
             c.orientation_sigma_rad = d.positive(v, k) * kDeg;
           } else if (key == "feedback_sigma_m") {
             c.position_sigma_m = d.positive(v, k);
           } else {
             const double share = d.number(v, k);
             if (share < 0) d.fail(v, k + ": must be >= 0");
             c.prior_share = share;
           }
         });
  // Applied at t_k + D, the measurement must still be inside the estimator's history.
  if (to_seconds(c.delay_ns) >= history_s)
    d.fail(delay_node ? *delay_node : (history_node ? *history_node : n),
           fmt::format("slam.feedback_delay_s: {} s must be below fusion.history_s ({} s)",
                       to_seconds(c.delay_ns), history_s));
}

}  // namespace

void FusionTuning::apply(fusion::EstimatorConfig& c) const {
  constexpr double kDeg = std::numbers::pi / 180.0;
  if (mag_enabled) c.mag.enabled = *mag_enabled;
  if (mag_calibrate) c.mag.calibrate = *mag_calibrate;
  if (mag_max_rate_hz) c.mag.max_rate_hz = *mag_max_rate_hz;
  if (mag_heading_sigma_deg) c.mag.noise.sigma_heading_rad = *mag_heading_sigma_deg * kDeg;
  if (mag_norm_tolerance) c.mag.norm_tolerance = *mag_norm_tolerance;
  if (mag_inclination_tolerance_deg)
    c.mag.inclination_tolerance_rad = *mag_inclination_tolerance_deg * kDeg;
  if (mag_field_from_model) c.mag.field_from_model = *mag_field_from_model;
  if (mag_field_prior) c.mag.field_prior = *mag_field_prior;
  if (mag_local_anomaly_uT) c.mag.reference.anomaly_norm_sigma_uT = *mag_local_anomaly_uT;
  if (mag_local_anomaly_deg)
    c.mag.reference.anomaly_inclination_sigma_rad = *mag_local_anomaly_deg * kDeg;
  if (gnss_error_correlation_s) c.gnss.error_correlation_s = *gnss_error_correlation_s;
  if (gnss_velocity_sigma_mps) c.gnss.velocity_sigma_mps = *gnss_velocity_sigma_mps;
  if (gnss_use_velocity) c.gnss.use_velocity = *gnss_use_velocity;
  if (gnss_sigma_scale) c.gnss.sigma_scale = *gnss_sigma_scale;
  if (zupt_enabled) c.zupt.enabled = *zupt_enabled;
  if (init_assume_forward) c.init.assume_forward = *init_assume_forward;
  if (init_gsf_max_sigma_deg) c.init.gsf_max_sigma_rad = *init_gsf_max_sigma_deg * kDeg;
  if (gsf_yaw_rate_bias_sigma_deg_s)
    c.init.gsf.yaw_rate_bias_sigma_rad_s = *gsf_yaw_rate_bias_sigma_deg_s * kDeg;
  if (gsf_yaw_noise_deg_s) c.init.gsf.yaw_noise_rad_s = *gsf_yaw_noise_deg_s * kDeg;
  if (gsf_tilt_bias_gain) c.init.gsf.tilt_bias_gain_per_s2 = *gsf_tilt_bias_gain;
  if (history_s) c.history_s = *history_s;
}

const std::vector<std::string>& pipeline_sections() {
  static const std::vector<std::string> names = {"devices", "calibration", "origin", "fusion",
                                                 "slam"};
  return names;
}

PipelineConfig read_pipeline_config(const YamlDoc& d, const YamlSections& sections) {
  PipelineConfig c;
  const auto given = [&](const char* name) -> const YAML::Node* {
    const auto it = sections.find(name);
    return it == sections.end() ? nullptr : &it->second;
  };
  if (const YAML::Node* v = given("fusion"); v && !v->IsNull()) c.fusion = read_fusion(d, *v);
  if (const YAML::Node* v = given("devices"); v && !v->IsNull()) read_devices(d, *v, c.devices);
  if (const YAML::Node* v = given("calibration"); v && !v->IsNull())
    read_calibration(d, *v, c.calibration);
  if (const YAML::Node* v = given("origin")) c.origin = read_origin(d, *v);
  if (const YAML::Node* v = given("slam"); v && !v->IsNull()) {
    const YAML::Node* fusion = given("fusion");
    const YAML::Node history =
        fusion && fusion->IsMap() ? (*fusion)["history_s"] : YAML::Node();
    read_slam(d, *v, c.fusion.history_s.value_or(fusion::EstimatorConfig{}.history_s),
              history ? &history : nullptr, c);
  }
  return c;
}

SessionCalibration merge_calibration(const SessionCalibration& session,
                                     const SessionCalibration& config) {
  SessionCalibration m = session;
  if (!m.cam0)
    m.cam0 = config.cam0;
  else if (config.cam0 && m.cam0->rate_hz == 0)
    m.cam0->rate_hz = config.cam0->rate_hz;
  if (!m.imu0)
    m.imu0 = config.imu0;
  else if (config.imu0) {
    if (m.imu0->update_rate_hz == 0) m.imu0->update_rate_hz = config.imu0->update_rate_hz;
    if (!m.imu0->gyroscope_bias_sigma) m.imu0->gyroscope_bias_sigma = config.imu0->gyroscope_bias_sigma;
    if (!m.imu0->accelerometer_bias_sigma)
      m.imu0->accelerometer_bias_sigma = config.imu0->accelerometer_bias_sigma;
  }
  if (!m.gnss0) m.gnss0 = config.gnss0;
  if (!m.mag0)
    m.mag0 = config.mag0;
  else if (config.mag0) {
    if (!m.mag0->declination_deg) m.mag0->declination_deg = config.mag0->declination_deg;
    if (!m.mag0->hard_iron_sigma_uT) m.mag0->hard_iron_sigma_uT = config.mag0->hard_iron_sigma_uT;
  }
  return m;
}

}  // namespace geoposed::pipeline
