#include "geoposed/simulate/device_profile.hpp"

#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>
#include <stdexcept>

#include "geoposed/simulate/rng.hpp"
#include "geoposed/simulate/scenario.hpp"

namespace geoposed::simulate {
namespace {

constexpr double kDegPerS = std::numbers::pi / 180.0;  // 1 deg/s in rad/s
constexpr double kMicroG = 9.80665e-6;                 // 1 ug in m/s^2

// Datasheet typical noise densities (docs/simulator.md, "Device profiles").
const ImuPart kBmi160{"BMI160", 0.007 * kDegPerS, 180.0 * kMicroG};
const ImuPart kIcm20948{"ICM-20948", 0.015 * kDegPerS, 230.0 * kMicroG};

const SentenceSetSpec kGgaOnly{"gga", {false, false, true, false, false, false}};
const SentenceSetSpec kRmcGga{"rmc-gga", {true, false, true, false, false, false}};
const SentenceSetSpec kFull{"full", {true, true, true, true, true, false}};

std::vector<DeviceProfile> make_profiles() {
  std::vector<DeviceProfile> v;
  {
    DeviceProfile p;
    p.name = "raw-iio";
    p.description =
        "a board with raw IIO sensors (BMI160/ICM-20948, LIS3MDL) and a u-blox-class receiver";
    p.hard_iron_uT = {5.0, 50.0};
    p.soft_iron = {0.0, 0.10};
    p.mag_noise_uT = {0.3, 0.5};
    p.mag_transients_per_min = {0.0, 0.0};
    p.mag_transient_uT = {0.0, 0.0};
    p.mag_transient_s = {1.0, 1.0};
    p.imu_parts = {kBmi160, kIcm20948};
    p.imu_noise_factor = {0.9, 1.3};
    p.accel_bias_mps2 = {0.0, 0.15};
    p.gyro_bias_rps = {0.0, 0.02};
    p.latency_ms = {30.0, 300.0};
    p.vertical_ratio = {1.5, 3.0};
    p.gm_tau_s = {20.0, 300.0};
    p.gst_probability = 0.5;
    p.multipath_fraction = {0.0, 0.10};
    p.multipath_outlier_m = {3.0, 15.0};
    p.sentence_sets = {kGgaOnly, kRmcGga, kFull};
    p.camera_yaw_deg = {-180.0, 180.0};
    p.camera_pitch_deg = {-30.0, 30.0};
    p.camera_roll_deg = {-180.0, 180.0};
    v.push_back(p);
  }
  {
    DeviceProfile p;
    p.name = "phone";
    p.description = "a phone or tablet: OS-calibrated magnetometer and gyro, chipset NMEA";
    p.hard_iron_uT = {0.0, 2.0};
    p.declared_hard_iron_sigma_uT = 2.0;  // the OS calibrates it and says so
    p.soft_iron = {0.0, 0.02};
    p.mag_noise_uT = {0.3, 0.6};
    p.mag_transients_per_min = {0.0, 0.0};
    p.mag_transient_uT = {0.0, 0.0};
    p.mag_transient_s = {1.0, 1.0};
    p.imu_parts = {kBmi160, kIcm20948};
    p.imu_noise_factor = {0.9, 1.2};
    p.accel_bias_mps2 = {0.0, 0.08};
    p.gyro_bias_rps = {0.0, 0.005};
    p.latency_ms = {30.0, 300.0};
    p.vertical_ratio = {1.5, 3.0};
    p.gm_tau_s = {20.0, 300.0};
    p.gst_probability = 0.2;
    p.multipath_fraction = {0.0, 0.10};
    p.multipath_outlier_m = {3.0, 15.0};
    p.sentence_sets = {kRmcGga, kFull};
    p.camera_yaw_deg = {-5.0, 5.0};
    p.camera_pitch_deg = {-5.0, 5.0};
    p.camera_roll_deg = {-3.0, 3.0};
    p.camera_roll_steps_deg = {0.0, 90.0, -90.0};  // portrait or either landscape
    v.push_back(p);
  }
  {
    DeviceProfile p;
    p.name = "car";
    p.description = "a device in a car: large hard iron of the body, passing-traffic disturbances";
    p.hard_iron_uT = {20.0, 80.0};
    p.soft_iron = {0.0, 0.15};
    p.mag_noise_uT = {0.3, 0.5};
    p.mag_transients_per_min = {1.0, 4.0};
    p.mag_transient_uT = {5.0, 30.0};
    p.mag_transient_s = {2.0, 6.0};
    p.imu_parts = {kBmi160, kIcm20948};
    p.imu_noise_factor = {1.0, 1.5};  // engine and road vibration
    p.accel_bias_mps2 = {0.0, 0.15};
    p.gyro_bias_rps = {0.0, 0.02};
    p.latency_ms = {30.0, 300.0};
    p.vertical_ratio = {1.5, 3.0};
    p.gm_tau_s = {20.0, 300.0};
    p.gst_probability = 0.5;
    p.multipath_fraction = {0.0, 0.10};
    p.multipath_outlier_m = {3.0, 15.0};
    p.sentence_sets = {kGgaOnly, kRmcGga, kFull};
    p.camera_yaw_deg = {-10.0, 10.0};
    p.camera_pitch_deg = {-10.0, 5.0};
    p.camera_roll_deg = {-3.0, 3.0};
    v.push_back(p);
  }
  {
    DeviceProfile p;  // the envelope of the three
    p.name = "random";
    p.description = "any device: every range the envelope of raw-iio, phone and car";
    p.hard_iron_uT = {0.0, 80.0};
    p.soft_iron = {0.0, 0.15};
    p.mag_noise_uT = {0.3, 0.6};
    p.mag_transients_per_min = {0.0, 4.0};
    p.mag_transient_uT = {5.0, 30.0};
    p.mag_transient_s = {2.0, 6.0};
    p.imu_parts = {kBmi160, kIcm20948};
    p.imu_noise_factor = {0.9, 1.5};
    p.accel_bias_mps2 = {0.0, 0.15};
    p.gyro_bias_rps = {0.0, 0.02};
    p.latency_ms = {30.0, 300.0};
    p.vertical_ratio = {1.5, 3.0};
    p.gm_tau_s = {20.0, 300.0};
    p.gst_probability = 0.5;
    p.multipath_fraction = {0.0, 0.10};
    p.multipath_outlier_m = {3.0, 15.0};
    p.sentence_sets = {kGgaOnly, kRmcGga, kFull};
    p.camera_yaw_deg = {-180.0, 180.0};
    p.camera_pitch_deg = {-30.0, 30.0};
    p.camera_roll_deg = {-180.0, 180.0};
    v.push_back(p);
  }
  return v;
}

double draw(Rng& rng, const Range& r) { return r.lo == r.hi ? r.lo : rng.uniform(r.lo, r.hi); }
double signed_draw(Rng& rng, const Range& r) {
  const double m = draw(rng, r);
  return rng.bernoulli(0.5) ? m : -m;
}
Eigen::Vector3d signed_vector(Rng& rng, const Range& r) {
  const double x = signed_draw(rng, r), y = signed_draw(rng, r), z = signed_draw(rng, r);
  return {x, y, z};
}

nlohmann::ordered_json vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace

const std::vector<DeviceProfile>& device_profiles() {
  static const std::vector<DeviceProfile> all = make_profiles();
  return all;
}

const DeviceProfile& find_device_profile(const std::string& name) {
  std::string names;
  for (const DeviceProfile& p : device_profiles()) {
    if (p.name == name) return p;
    names += (names.empty() ? "" : ", ") + p.name;
  }
  throw std::invalid_argument("unknown device profile '" + name + "' (known: " + names + ")");
}

DeviceDraw draw_device(const DeviceProfile& p, std::uint64_t seed, double duration_s) {
  // One stream per profile; the order of the draws below is part of the format (changing
  // it changes every profiled session).
  Rng rng(seed, "device." + p.name);
  DeviceDraw d;
  d.profile = p.name;
  d.seed = seed;
  // Magnetometer.
  d.hard_iron_uT = signed_vector(rng, p.hard_iron_uT);
  d.declared_hard_iron_sigma_uT = p.declared_hard_iron_sigma_uT;  // no draw: the RNG stream is unchanged
  d.soft_iron_level = draw(rng, p.soft_iron);
  const double s = d.soft_iron_level;
  for (int i = 0; i < 3; ++i) d.soft_iron(i, i) = 1.0 + rng.uniform(-s, s);
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j) d.soft_iron(i, j) = d.soft_iron(j, i) = rng.uniform(-s, s) / 2;
  d.mag_noise_uT = draw(rng, p.mag_noise_uT);
  const double per_min = draw(rng, p.mag_transients_per_min);
  if (per_min > 0) {
    // Poisson arrivals: exponential gaps.
    for (double t = 0;;) {
      t += -std::log(1.0 - rng.uniform()) * 60.0 / per_min;
      if (t >= duration_s) break;
      MagTransient tr;
      tr.t_s = t;
      tr.duration_s = draw(rng, p.mag_transient_s);
      const Eigen::Vector3d dir(rng.normal(), rng.normal(), rng.normal());
      tr.field_W = dir.normalized() * draw(rng, p.mag_transient_uT);
      d.mag_transients.push_back(tr);
    }
  }
  // IMU.
  const ImuPart& part = p.imu_parts[static_cast<std::size_t>(
      rng.uniform_int(0, static_cast<int>(p.imu_parts.size()) - 1))];
  d.imu_part = part.name;
  d.gyroscope_noise_density = part.gyroscope_noise_density;
  d.accelerometer_noise_density = part.accelerometer_noise_density;
  d.imu_noise_factor = draw(rng, p.imu_noise_factor);
  d.accel_bias_mps2 = signed_vector(rng, p.accel_bias_mps2);
  d.gyro_bias_rps = signed_vector(rng, p.gyro_bias_rps);
  // GNSS.
  d.latency_ms = draw(rng, p.latency_ms);
  d.vertical_ratio = draw(rng, p.vertical_ratio);
  d.gm_tau_s = draw(rng, p.gm_tau_s);
  const SentenceSetSpec& set = p.sentence_sets[static_cast<std::size_t>(
      rng.uniform_int(0, static_cast<int>(p.sentence_sets.size()) - 1))];
  d.sentence_set = set.name;
  d.sentences = set.sentences;
  const bool gst = rng.bernoulli(p.gst_probability);
  d.sentences.gst = gst && set.name != "gga";  // "GGA only" is only GGA
  d.multipath_fraction = draw(rng, p.multipath_fraction);
  d.multipath_outlier_m = p.multipath_outlier_m;
  // Camera mounting.
  d.camera_yaw_deg = draw(rng, p.camera_yaw_deg);
  d.camera_pitch_deg = draw(rng, p.camera_pitch_deg);
  d.camera_roll_deg = draw(rng, p.camera_roll_deg);
  if (!p.camera_roll_steps_deg.empty())
    d.camera_roll_deg += p.camera_roll_steps_deg[static_cast<std::size_t>(
        rng.uniform_int(0, static_cast<int>(p.camera_roll_steps_deg.size()) - 1))];
  return d;
}

void apply_device(const DeviceDraw& d, Scenario& s) {
  MagConfig& m = s.mag0;
  m.hard_iron_uT = d.hard_iron_uT;
  m.declared_hard_iron_sigma_uT = d.declared_hard_iron_sigma_uT;
  m.soft_iron = d.soft_iron;
  m.noise_uT = d.mag_noise_uT;
  m.transients = d.mag_transients;

  ImuConfig& imu = s.imu0;
  imu.noise.gyroscope_noise_density = d.gyroscope_noise_density;
  imu.noise.accelerometer_noise_density = d.accelerometer_noise_density;
  imu.noise_factor = d.imu_noise_factor;
  imu.initial_accel_bias = d.accel_bias_mps2;
  imu.initial_gyro_bias = d.gyro_bias_rps;
  imu.noise.gyroscope_bias_sigma.reset();  // a raw part declares nothing (imu_model.hpp)
  imu.noise.accelerometer_bias_sigma.reset();

  GnssConfig& g = s.gnss0;
  g.latency_min_ms = std::max(0.0, d.latency_ms - 10.0);
  g.latency_max_ms = d.latency_ms + 10.0;
  for (GnssErrorParams* e : {&g.main, &g.rtk_float}) {
    e->gm_v_m = d.vertical_ratio * e->gm_h_m;
    e->white_v_m = d.vertical_ratio * e->white_h_m / std::sqrt(2.0);  // white_h is 2D
    e->gm_tau_s = d.gm_tau_s;
  }
  g.sentences = d.sentences;
  g.outlier_fraction = d.multipath_fraction;
  g.outlier_min_m = d.multipath_outlier_m.lo;
  g.outlier_max_m = d.multipath_outlier_m.hi;

  s.cam0.yaw_deg += d.camera_yaw_deg;
  s.cam0.pitch_deg += d.camera_pitch_deg;
  s.cam0.roll_deg += d.camera_roll_deg;
}

std::string device_json(const DeviceDraw& d) {
  using nlohmann::ordered_json;
  ordered_json j;
  j["format"] = "geoposed-device-truth";
  j["version"] = 1;
  j["profile"] = d.profile;
  j["seed"] = d.seed;
  ordered_json S = ordered_json::array();
  for (int r = 0; r < 3; ++r)
    S.push_back({d.soft_iron(r, 0), d.soft_iron(r, 1), d.soft_iron(r, 2)});
  ordered_json transients = ordered_json::array();
  for (const MagTransient& t : d.mag_transients)
    transients.push_back(
        {{"t_s", t.t_s}, {"duration_s", t.duration_s}, {"peak_field_W_uT", vec(t.field_W)}});
  j["mag0"] = {{"hard_iron_uT", vec(d.hard_iron_uT)},
               {"hard_iron_norm_uT", d.hard_iron_uT.norm()},
               {"soft_iron", S},
               {"soft_iron_level", d.soft_iron_level},
               {"noise_uT", d.mag_noise_uT},
               {"transients", transients}};
  j["imu0"] = {{"part", d.imu_part},
               {"datasheet_gyroscope_noise_density", d.gyroscope_noise_density},
               {"datasheet_accelerometer_noise_density", d.accelerometer_noise_density},
               {"noise_factor", d.imu_noise_factor},
               {"initial_accel_bias_mps2", vec(d.accel_bias_mps2)},
               {"initial_gyro_bias_rps", vec(d.gyro_bias_rps)}};
  const NmeaSentenceSet& n = d.sentences;
  ordered_json sentences = ordered_json::array();
  for (const auto& [on, name] : {std::pair{n.rmc, "RMC"},
                                 {n.vtg, "VTG"},
                                 {n.gga, "GGA"},
                                 {n.gsa, "GSA"},
                                 {n.gsv, "GSV"},
                                 {n.gst, "GST"}})
    if (on) sentences.push_back(name);
  j["gnss0"] = {{"latency_ms", d.latency_ms},
                {"latency_jitter_ms", 10.0},
                {"vertical_ratio", d.vertical_ratio},
                {"gm_tau_s", d.gm_tau_s},
                {"sentence_set", d.sentence_set},
                {"sentences", sentences},
                {"gst", n.gst},
                {"multipath_outlier_fraction", d.multipath_fraction},
                {"multipath_outlier_m", {d.multipath_outlier_m.lo, d.multipath_outlier_m.hi}}};
  j["cam0"] = {{"yaw_deg", d.camera_yaw_deg},
               {"pitch_deg", d.camera_pitch_deg},
               {"roll_deg", d.camera_roll_deg}};
  return j.dump(2) + "\n";
}

}  // namespace geoposed::simulate
