#include "geoposed/simulate/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>
#include <tuple>
#include <stdexcept>

#include "geoposed/core/error.hpp"
#include "geoposed/core/yaml.hpp"
#include "geoposed/drivers/nmea/writer.hpp"

namespace geoposed::simulate {
namespace fs = std::filesystem;
using drivers::nmea::utc_ns_from_civil;

CameraConfig::CameraConfig() {
  CameraCalibration& c = calibration;
  c.camera_model = "pinhole";
  c.fu = c.fv = 500.0;
  c.pu = 319.5;
  c.pv = 239.5;
  c.distortion_model = DistortionModel::kRadTan;
  c.distortion_coeffs = {-0.06, 0.012, 2e-4, -3e-4};
  c.width = 640;
  c.height = 480;
  c.rate_hz = 20.0;
  c.timeshift_cam_imu_s = 0.0;
}

namespace {

// The scenario's readers over core's YamlDoc (the one validation helper): typed values
// of optional keys, errors InputError(file, line, "key: ...").
class Reader {
 public:
  explicit Reader(const YamlDoc& doc) : doc_(doc) {}

  [[noreturn]] void fail(const YAML::Node& n, const std::string& key,
                         const std::string& msg) const {
    doc_.fail(n, key, msg);
  }

  // Every key of `map` must be in `allowed`.
  void keys(const YAML::Node& map, const std::string& path,
            std::initializer_list<const char*> allowed) const {
    doc_.check_keys(map, path, std::set<std::string>(allowed.begin(), allowed.end()));
  }

  static std::string join(const std::string& path, const std::string& key) {
    return yaml_join(path, key);
  }

  template <typename T>
  T scalar(const YAML::Node& n, const std::string& key, const char* what) const {
    if (!n.IsScalar()) fail(n, key, std::string("expected ") + what);
    T value{};
    if (!YAML::convert<T>::decode(n, value))
      fail(n, key, std::string("expected ") + what + ", got '" + n.Scalar() + "'");
    return value;
  }

  void get(const YAML::Node& m, const std::string& path, const char* key, double& out) const {
    if (const YAML::Node n = m[key]) out = doc_.number(n, join(path, key));
  }
  void get(const YAML::Node& m, const std::string& path, const char* key, int& out) const {
    if (const YAML::Node n = m[key]) out = static_cast<int>(doc_.whole(n, join(path, key)));
  }
  void get(const YAML::Node& m, const std::string& path, const char* key,
           std::uint64_t& out) const {
    if (const YAML::Node n = m[key])
      out = scalar<std::uint64_t>(n, join(path, key), "a non-negative integer");
  }
  void get(const YAML::Node& m, const std::string& path, const char* key, bool& out) const {
    if (const YAML::Node n = m[key]) out = doc_.boolean(n, join(path, key));
  }
  void get(const YAML::Node& m, const std::string& path, const char* key, std::string& out) const {
    if (const YAML::Node n = m[key]) out = doc_.string(n, join(path, key));
  }
  std::vector<double> numbers(const YAML::Node& n, const std::string& key,
                              std::size_t count) const {
    return doc_.numbers(n, key, count);
  }
  void get(const YAML::Node& m, const std::string& path, const char* key,
           Eigen::Vector3d& out) const {
    if (const YAML::Node n = m[key]) {
      const auto v = numbers(n, join(path, key), 3);
      out = Eigen::Vector3d(v[0], v[1], v[2]);
    }
  }
  void get(const YAML::Node& m, const std::string& path, const char* key,
           std::optional<Eigen::Vector3d>& out) const {
    if (m[key]) {
      Eigen::Vector3d v;
      get(m, path, key, v);
      out = v;
    }
  }
  void get(const YAML::Node& m, const std::string& path, const char* key,
           Eigen::Vector2d& out) const {
    if (const YAML::Node n = m[key]) {
      const auto v = numbers(n, join(path, key), 2);
      out = Eigen::Vector2d(v[0], v[1]);
    }
  }
  void positive(const YAML::Node& m, const std::string& path, const char* key, double value) const {
    if (!(value > 0)) fail(m[key] ? m[key] : m, join(path, key), "must be > 0");
  }
  void non_negative(const YAML::Node& m, const std::string& path, const char* key,
                    double value) const {
    if (!(value >= 0)) fail(m[key] ? m[key] : m, join(path, key), "must be >= 0");
  }

 private:
  const YamlDoc& doc_;
};

void read_scene(const Reader& r, const YAML::Node& n, SceneConfig& s) {
  const std::string p = "scene";
  r.keys(n, p,
         {"layout", "seed", "square_half_x_m", "square_half_y_m", "street_length_m",
          "street_width_m", "min_height_m", "max_height_m", "facade_texel_m", "ground_texel_m",
          "mag_disturbed_fraction", "facades", "sun"});
  r.get(n, p, "layout", s.layout);
  if (s.layout != "graz" && s.layout != "empty")
    r.fail(n["layout"], "scene.layout", "expected graz or empty");
  r.get(n, p, "seed", s.seed);
  r.get(n, p, "square_half_x_m", s.square_half_x_m);
  r.get(n, p, "square_half_y_m", s.square_half_y_m);
  r.get(n, p, "street_length_m", s.street_length_m);
  r.get(n, p, "street_width_m", s.street_width_m);
  r.get(n, p, "min_height_m", s.min_height_m);
  r.get(n, p, "max_height_m", s.max_height_m);
  r.get(n, p, "facade_texel_m", s.facade_texel_m);
  r.get(n, p, "ground_texel_m", s.ground_texel_m);
  r.get(n, p, "mag_disturbed_fraction", s.mag_disturbed_fraction);
  r.get(n, p, "sun", s.sun_W);
  for (const char* k : {"square_half_x_m", "square_half_y_m", "street_length_m", "street_width_m",
                        "min_height_m", "facade_texel_m", "ground_texel_m"})
    if (n[k]) r.positive(n, p, k, n[k].as<double>());
  if (s.max_height_m < s.min_height_m) r.fail(n, "scene.max_height_m", "must be >= min_height_m");
  if (const YAML::Node fs = n["facades"]) {
    if (!fs.IsSequence()) r.fail(fs, "scene.facades", "expected a list");
    for (std::size_t i = 0; i < fs.size(); ++i) {
      const std::string q = "scene.facades[" + std::to_string(i) + "]";
      const YAML::Node f = fs[i];
      r.keys(f, q, {"from", "to", "height_m", "base_m", "texture", "checker_square_m"});
      if (!f["from"] || !f["to"]) r.fail(f, q, "needs 'from' and 'to'");
      FacadeSpec spec;
      r.get(f, q, "from", spec.from);
      r.get(f, q, "to", spec.to);
      r.get(f, q, "height_m", spec.height_m);
      r.get(f, q, "base_m", spec.base_m);
      r.get(f, q, "texture", spec.texture);
      r.get(f, q, "checker_square_m", spec.checker_square_m);
      if (spec.texture != "facade" && spec.texture != "checker")
        r.fail(f["texture"], q + ".texture", "expected facade or checker");
      r.positive(f, q, "height_m", spec.height_m);
      r.positive(f, q, "checker_square_m", spec.checker_square_m);
      s.facades.push_back(spec);
    }
  }
}

void read_trajectory(const Reader& r, const YAML::Node& n, TrajectoryConfig& t) {
  const std::string p = "trajectory";
  r.keys(n, p,
         {"route",
          "start_arclength_m",
          "speed_mps",
          "max_lateral_accel",
          "max_longitudinal_accel",
          "corner_radius_m",
          "height_m",
          "start_still_s",
          "ramp_s",
          "stops",
          "yaw_offset_deg",
          "tilt_up_deg",
          "pans",
          "step_hz",
          "bob_m",
          "sway_m",
          "gait_pitch_deg",
          "gait_roll_deg",
          "tremor_deg",
          "imu_mount"});
  if (const YAML::Node route = n["route"]) {
    if (!route.IsSequence() || route.size() < 2)
      r.fail(route, "trajectory.route", "expected a list of at least 2 [x, y] points");
    t.route.clear();
    for (const YAML::Node& pt : route) {
      const auto v = r.numbers(pt, "trajectory.route", 2);
      t.route.emplace_back(v[0], v[1]);
    }
  }
  r.get(n, p, "start_arclength_m", t.start_arclength_m);
  r.get(n, p, "speed_mps", t.speed_mps);
  r.get(n, p, "max_lateral_accel", t.max_lateral_accel);
  r.get(n, p, "max_longitudinal_accel", t.max_longitudinal_accel);
  r.get(n, p, "corner_radius_m", t.corner_radius_m);
  r.get(n, p, "height_m", t.height_m);
  r.get(n, p, "start_still_s", t.start_still_s);
  r.get(n, p, "ramp_s", t.ramp_s);
  r.get(n, p, "yaw_offset_deg", t.yaw_offset_deg);
  r.get(n, p, "tilt_up_deg", t.tilt_up_deg);
  r.get(n, p, "step_hz", t.step_hz);
  r.get(n, p, "bob_m", t.bob_m);
  r.get(n, p, "sway_m", t.sway_m);
  r.get(n, p, "gait_pitch_deg", t.gait_pitch_deg);
  r.get(n, p, "gait_roll_deg", t.gait_roll_deg);
  r.get(n, p, "tremor_deg", t.tremor_deg);
  r.get(n, p, "imu_mount", t.imu_mount);
  if (t.imu_mount != "tablet" && t.imu_mount != "vehicle")
    r.fail(n["imu_mount"], "trajectory.imu_mount", "expected tablet or vehicle");
  r.positive(n, p, "speed_mps", t.speed_mps);
  r.positive(n, p, "max_lateral_accel", t.max_lateral_accel);
  r.positive(n, p, "max_longitudinal_accel", t.max_longitudinal_accel);
  r.positive(n, p, "ramp_s", t.ramp_s);
  r.non_negative(n, p, "start_still_s", t.start_still_s);
  r.non_negative(n, p, "corner_radius_m", t.corner_radius_m);
  if (const YAML::Node stops = n["stops"]) {
    if (!stops.IsSequence()) r.fail(stops, "trajectory.stops", "expected a list");
    for (std::size_t i = 0; i < stops.size(); ++i) {
      const std::string q = "trajectory.stops[" + std::to_string(i) + "]";
      r.keys(stops[i], q, {"t_s", "duration_s", "pan_deg"});
      Stop s;
      r.get(stops[i], q, "t_s", s.t_s);
      r.get(stops[i], q, "duration_s", s.duration_s);
      r.get(stops[i], q, "pan_deg", s.pan_deg);
      r.non_negative(stops[i], q, "duration_s", s.duration_s);
      t.stops.push_back(s);
    }
  }
  if (const YAML::Node pans = n["pans"]) {
    if (!pans.IsSequence()) r.fail(pans, "trajectory.pans", "expected a list");
    for (std::size_t i = 0; i < pans.size(); ++i) {
      const std::string q = "trajectory.pans[" + std::to_string(i) + "]";
      r.keys(pans[i], q, {"amplitude_deg", "period_s"});
      Pan s;
      r.get(pans[i], q, "amplitude_deg", s.amplitude_deg);
      r.get(pans[i], q, "period_s", s.period_s);
      r.positive(pans[i], q, "period_s", s.period_s);
      t.pans.push_back(s);
    }
  }
}

void read_cam(const Reader& r, const YAML::Node& n, CameraConfig& c) {
  const std::string p = "cam0";
  r.keys(n, p,
         {"enabled",
          "rate_hz",
          "resolution",
          "intrinsics",
          "distortion_model",
          "distortion_coeffs",
          "timeshift_cam_imu",
          "yaw_deg",
          "pitch_deg",
          "roll_deg",
          "p_BC",
          "start_s",
          "exposure_ms",
          "blur_samples",
          "read_noise_dn",
          "shot_noise_dn",
          "vignetting",
          "auto_exposure",
          "target_mean",
          "ae_time_constant_s",
          "exposure_wobble",
          "exposure_wobble_period_s"});
  CameraCalibration& k = c.calibration;
  r.get(n, p, "enabled", c.enabled);
  r.get(n, p, "rate_hz", k.rate_hz);
  if (const YAML::Node res = n["resolution"]) {
    const auto v = r.numbers(res, "cam0.resolution", 2);
    const auto size = image_size(v[0], v[1]);
    if (!size || size->first < 16 || size->second < 16 || size->first > 8192 ||
        size->second > 8192)
      r.fail(res, "cam0.resolution", "expected [width, height], whole numbers from 16 to 8192");
    std::tie(k.width, k.height) = *size;
  }
  if (const YAML::Node in = n["intrinsics"]) {
    const auto v = r.numbers(in, "cam0.intrinsics", 4);
    k.fu = v[0];
    k.fv = v[1];
    k.pu = v[2];
    k.pv = v[3];
    if (!(k.fu > 0 && k.fv > 0)) r.fail(in, "cam0.intrinsics", "focal lengths must be > 0");
  }
  if (const YAML::Node d = n["distortion_model"]) {
    const auto m =
        parse_distortion_model(r.scalar<std::string>(d, "cam0.distortion_model", "a string"));
    if (!m || *m == DistortionModel::kEquidistant)
      r.fail(d, "cam0.distortion_model", "expected radtan or none");
    k.distortion_model = *m;
    if (*m == DistortionModel::kNone) k.distortion_coeffs.clear();
  }
  if (const YAML::Node d = n["distortion_coeffs"]) {
    k.distortion_coeffs = r.numbers(d, "cam0.distortion_coeffs", 0);
  }
  const std::size_t need = k.distortion_model == DistortionModel::kRadTan ? 4 : 0;
  if (k.distortion_coeffs.size() != need)
    r.fail(n["distortion_coeffs"] ? n["distortion_coeffs"] : n, "cam0.distortion_coeffs",
           "expected " + std::to_string(need) + " coefficients for this distortion_model");
  r.get(n, p, "timeshift_cam_imu", k.timeshift_cam_imu_s);
  r.get(n, p, "yaw_deg", c.yaw_deg);
  r.get(n, p, "pitch_deg", c.pitch_deg);
  r.get(n, p, "roll_deg", c.roll_deg);
  r.get(n, p, "p_BC", c.p_BC);
  r.get(n, p, "start_s", c.start_s);
  ImagerConfig& im = c.imager;
  r.get(n, p, "exposure_ms", im.exposure_ms);
  r.get(n, p, "blur_samples", im.blur_samples);
  r.get(n, p, "read_noise_dn", im.read_noise_dn);
  r.get(n, p, "shot_noise_dn", im.shot_noise_dn);
  r.get(n, p, "vignetting", im.vignetting);
  r.get(n, p, "auto_exposure", im.auto_exposure);
  r.get(n, p, "target_mean", im.target_mean);
  r.get(n, p, "ae_time_constant_s", im.ae_time_constant_s);
  r.get(n, p, "exposure_wobble", im.exposure_wobble);
  r.get(n, p, "exposure_wobble_period_s", im.exposure_wobble_period_s);
  r.positive(n, p, "rate_hz", k.rate_hz);
  r.non_negative(n, p, "exposure_ms", im.exposure_ms);
  r.non_negative(n, p, "start_s", c.start_s);
  r.positive(n, p, "exposure_wobble_period_s", im.exposure_wobble_period_s);
  if (im.blur_samples < 1 || im.blur_samples > 64)
    r.fail(n["blur_samples"], "cam0.blur_samples", "expected 1..64");
}

void read_imu(const Reader& r, const YAML::Node& n, ImuConfig& c) {
  const std::string p = "imu0";
  r.keys(n, p,
         {"update_rate", "gyroscope_noise_density", "gyroscope_random_walk",
          "accelerometer_noise_density", "accelerometer_random_walk", "gyroscope_bias_sigma",
          "accelerometer_bias_sigma", "gravity_mps2", "initial_gyro_bias_sigma",
          "initial_accel_bias_sigma", "initial_gyro_bias", "initial_accel_bias"});
  r.get(n, p, "update_rate", c.noise.update_rate_hz);
  r.get(n, p, "gyroscope_noise_density", c.noise.gyroscope_noise_density);
  r.get(n, p, "gyroscope_random_walk", c.noise.gyroscope_random_walk);
  r.get(n, p, "accelerometer_noise_density", c.noise.accelerometer_noise_density);
  r.get(n, p, "accelerometer_random_walk", c.noise.accelerometer_random_walk);
  // What session.yaml declares (imu_model.hpp): a number, or null to declare nothing.
  for (const auto& [key, declared] :
       {std::pair{"gyroscope_bias_sigma", &c.noise.gyroscope_bias_sigma},
        std::pair{"accelerometer_bias_sigma", &c.noise.accelerometer_bias_sigma}}) {
    if (!n[key]) continue;
    if (n[key].IsNull()) {
      declared->reset();
      continue;
    }
    double v = 0.0;
    r.get(n, p, key, v);
    r.positive(n, p, key, v);
    *declared = v;
  }
  r.get(n, p, "gravity_mps2", c.gravity_mps2);
  r.get(n, p, "initial_gyro_bias_sigma", c.initial_gyro_bias_sigma);
  r.get(n, p, "initial_accel_bias_sigma", c.initial_accel_bias_sigma);
  r.get(n, p, "initial_gyro_bias", c.initial_gyro_bias);
  r.get(n, p, "initial_accel_bias", c.initial_accel_bias);
  r.positive(n, p, "update_rate", c.noise.update_rate_hz);
  const double period = 1e9 / c.noise.update_rate_hz;
  if (std::abs(period - std::round(period)) > 1e-6)
    r.fail(n["update_rate"], "imu0.update_rate", "1e9 / rate must be a whole number of ns");
  for (const char* k :
       {"gyroscope_noise_density", "gyroscope_random_walk", "accelerometer_noise_density",
        "accelerometer_random_walk", "initial_gyro_bias_sigma", "initial_accel_bias_sigma"})
    if (n[k]) r.non_negative(n, p, k, n[k].as<double>());
}

void read_gnss(const Reader& r, const YAML::Node& n, GnssConfig& g) {
  const std::string p = "gnss0";
  r.keys(n, p,
         {"enabled", "receiver", "rate_hz", "p_imu_antenna", "latency_min_ms", "latency_max_ms",
          "baud", "corrupt_fraction", "outages", "elevation_mask_deg", "nlos_probability",
          "sigma_misestimate", "rtk_float_after_outage_s", "geoid_separation_m",
          "satellites_per_constellation", "error", "rtk_float_error"});
  r.get(n, p, "enabled", g.enabled);
  r.get(n, p, "receiver", g.receiver);
  try {
    g.set_receiver_defaults();
  } catch (const std::invalid_argument& e) {
    r.fail(n["receiver"], "gnss0.receiver", "expected consumer, sbas or rtk");
  }
  r.get(n, p, "rate_hz", g.rate_hz);
  r.get(n, p, "p_imu_antenna", g.p_imu_antenna);
  r.get(n, p, "latency_min_ms", g.latency_min_ms);
  r.get(n, p, "latency_max_ms", g.latency_max_ms);
  r.get(n, p, "baud", g.baud);
  r.get(n, p, "corrupt_fraction", g.corrupt_fraction);
  r.get(n, p, "elevation_mask_deg", g.elevation_mask_deg);
  r.get(n, p, "nlos_probability", g.nlos_probability);
  r.get(n, p, "sigma_misestimate", g.sigma_misestimate);
  r.get(n, p, "rtk_float_after_outage_s", g.rtk_float_after_outage_s);
  r.get(n, p, "geoid_separation_m", g.geoid_separation_m);
  r.get(n, p, "satellites_per_constellation", g.satellites_per_constellation);
  g.geoid_separation_m = std::round(g.geoid_separation_m * 10.0) / 10.0;
  r.positive(n, p, "rate_hz", g.rate_hz);
  const double period_cs = 100.0 / g.rate_hz;
  if (g.rate_hz > 20 || std::abs(period_cs - std::round(period_cs)) > 1e-9)
    r.fail(n["rate_hz"], "gnss0.rate_hz",
           "expected a rate whose period is whole centiseconds, <= 20 Hz");
  r.positive(n, p, "baud", g.baud);
  if (g.latency_max_ms < g.latency_min_ms || g.latency_min_ms < 0)
    r.fail(n, "gnss0.latency_max_ms", "expected 0 <= latency_min_ms <= latency_max_ms");
  if (!(g.corrupt_fraction >= 0 && g.corrupt_fraction <= 1))
    r.fail(n["corrupt_fraction"], "gnss0.corrupt_fraction", "expected 0..1");
  if (g.satellites_per_constellation < 1 || g.satellites_per_constellation > 32)
    r.fail(n["satellites_per_constellation"], "gnss0.satellites_per_constellation",
           "expected 1..32");
  auto read_error = [&](const char* key, GnssErrorParams& e) {
    if (const YAML::Node m = n[key]) {
      const std::string q = p + "." + key;
      r.keys(m, q,
             {"white_h_m", "white_v_m", "gm_h_m", "gm_v_m", "gm_tau_s", "multipath_scale",
              "velocity_sigma_mps"});
      r.get(m, q, "white_h_m", e.white_h_m);
      r.get(m, q, "white_v_m", e.white_v_m);
      r.get(m, q, "gm_h_m", e.gm_h_m);
      r.get(m, q, "gm_v_m", e.gm_v_m);
      r.get(m, q, "gm_tau_s", e.gm_tau_s);
      r.get(m, q, "multipath_scale", e.multipath_scale);
      r.get(m, q, "velocity_sigma_mps", e.velocity_sigma_mps);
      r.positive(m, q, "gm_tau_s", e.gm_tau_s);
    }
  };
  read_error("error", g.main);
  read_error("rtk_float_error", g.rtk_float);
  if (const YAML::Node o = n["outages"]) {
    if (!o.IsSequence()) r.fail(o, "gnss0.outages", "expected a list");
    for (std::size_t i = 0; i < o.size(); ++i) {
      const std::string q = "gnss0.outages[" + std::to_string(i) + "]";
      r.keys(o[i], q, {"t_s", "duration_s"});
      GnssOutage out;
      r.get(o[i], q, "t_s", out.t_s);
      r.get(o[i], q, "duration_s", out.duration_s);
      r.non_negative(o[i], q, "duration_s", out.duration_s);
      g.outages.push_back(out);
    }
  }
}

void read_mag(const Reader& r, const YAML::Node& n, MagConfig& m) {
  const std::string p = "mag0";
  r.keys(n, p,
         {"enabled", "rate_hz", "declination_deg", "inclination_deg", "intensity_uT",
          "hard_iron_uT", "soft_iron", "noise_uT", "disturbances", "hard_iron_sigma_uT"});
  r.get(n, p, "enabled", m.enabled);
  r.get(n, p, "rate_hz", m.rate_hz);
  r.get(n, p, "declination_deg", m.declination_deg);
  r.get(n, p, "inclination_deg", m.inclination_deg);
  r.get(n, p, "intensity_uT", m.intensity_uT);
  if (n["hard_iron_uT"]) m.declared_hard_iron_sigma_uT.reset();  // raw unless declared
  r.get(n, p, "hard_iron_uT", m.hard_iron_uT);
  if (n["hard_iron_sigma_uT"]) {
    double v = 0.0;
    r.get(n, p, "hard_iron_sigma_uT", v);
    r.positive(n, p, "hard_iron_sigma_uT", v);
    m.declared_hard_iron_sigma_uT = v;
  }
  r.get(n, p, "noise_uT", m.noise_uT);
  r.get(n, p, "disturbances", m.disturbances);
  if (const YAML::Node s = n["soft_iron"]) {
    const auto v = r.numbers(s, "mag0.soft_iron", 9);
    m.soft_iron << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8];
  }
  r.positive(n, p, "rate_hz", m.rate_hz);
  r.non_negative(n, p, "noise_uT", m.noise_uT);
}

}  // namespace

Scenario parse_scenario(const std::string& text, const fs::path& source) {
  const YamlDoc doc = YamlDoc::parse(text, source);
  const YAML::Node& root = doc.root();
  Reader r(doc);
  r.keys(root, "",
         {"name", "description", "duration_s", "origin", "utc_start", "scene", "trajectory", "cam0",
          "imu0", "gnss0", "mag0", "pps0"});
  Scenario s;
  s.source = source;
  s.gnss0.set_receiver_defaults();
  r.get(root, "", "name", s.name);
  if (s.name.empty()) s.name = source.stem().string();
  r.get(root, "", "description", s.description);
  r.get(root, "", "duration_s", s.duration_s);
  r.positive(root, "", "duration_s", s.duration_s);
  if (s.duration_s > 86400) r.fail(root["duration_s"], "duration_s", "at most one day");
  if (const YAML::Node o = root["origin"]) {
    r.keys(o, "origin", {"latitude_deg", "longitude_deg", "height_m"});
    r.get(o, "origin", "latitude_deg", s.origin.latitude_deg);
    r.get(o, "origin", "longitude_deg", s.origin.longitude_deg);
    r.get(o, "origin", "height_m", s.origin.height_m);
    if (std::abs(s.origin.latitude_deg) > 85)
      r.fail(o["latitude_deg"], "origin.latitude_deg", "expected -85..85");
    if (std::abs(s.origin.longitude_deg) > 180)
      r.fail(o["longitude_deg"], "origin.longitude_deg", "expected -180..180");
  }
  r.get(root, "", "utc_start", s.utc_start);
  {
    int Y, M, D, h, m;
    double sec;
    char tail = 0;
    if (std::sscanf(s.utc_start.c_str(), "%4d-%2d-%2dT%2d:%2d:%lf%c", &Y, &M, &D, &h, &m, &sec,
                    &tail) < 6 ||
        (tail && tail != 'Z') || Y < 1980 || M < 1 || M > 12 || D < 1 || D > 31 || h > 23 ||
        m > 59 || sec < 0 || sec >= 60)
      r.fail(root["utc_start"] ? root["utc_start"] : root, "utc_start",
             "expected YYYY-MM-DDThh:mm:ss[Z]");
    s.utc_start_ns = utc_ns_from_civil(Y, M, D, h, m, sec);
  }
  if (const YAML::Node n = root["scene"]) read_scene(r, n, s.scene);
  if (const YAML::Node n = root["trajectory"]) read_trajectory(r, n, s.trajectory);
  if (s.trajectory.route.size() < 2)
    r.fail(root, "trajectory.route", "required (at least 2 points)");
  if (const YAML::Node n = root["cam0"]) read_cam(r, n, s.cam0);
  if (const YAML::Node n = root["imu0"]) read_imu(r, n, s.imu0);
  if (const YAML::Node n = root["gnss0"]) read_gnss(r, n, s.gnss0);
  if (const YAML::Node n = root["mag0"]) read_mag(r, n, s.mag0);
  if (const YAML::Node n = root["pps0"]) {
    r.keys(n, "pps0", {"enabled", "offset_us", "jitter_us"});
    r.get(n, "pps0", "enabled", s.pps0.enabled);
    r.get(n, "pps0", "offset_us", s.pps0.offset_us);
    r.get(n, "pps0", "jitter_us", s.pps0.jitter_us);
    r.non_negative(n, "pps0", "jitter_us", s.pps0.jitter_us);
  }
  return s;
}

Scenario load_scenario_file(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file, "cannot open scenario file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_scenario(ss.str(), file);
}

Scenario find_scenario(const std::string& name) {
  for (const BuiltinScenario& b : builtin_scenarios())
    if (b.name == name) return parse_scenario(b.yaml, fs::path("<builtin>") / (name + ".yaml"));
  const bool looks_like_path =
      name.find('/') != std::string::npos || name.ends_with(".yaml") || name.ends_with(".yml");
  if (looks_like_path || fs::exists(name)) return load_scenario_file(name);
  std::string names;
  for (const BuiltinScenario& b : builtin_scenarios())
    names += (names.empty() ? "" : ", ") + b.name;
  throw InputError(name, "no such scenario (built in: " + names + "; or give a .yaml file)");
}

}  // namespace geoposed::simulate
