// Device profiles: every draw lies in its profile's ranges, is the same for the same seed
// and differs between seeds; the simulated session carries the drawn defects (the raw
// magnetometer reads the field plus the drawn hard iron, the IMU starts with the drawn
// biases, the receiver sends the drawn sentences with the drawn latency), while
// session.yaml only has what a real device would tell (its IMU part's datasheet noise).

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "geoposed/core/session_reader.hpp"
#include "geoposed/simulate/device_profile.hpp"
#include "geoposed/simulate/mag_model.hpp"
#include "geoposed/simulate/simulator.hpp"
#include "temp_dir.hpp"
#include "test_scenarios.hpp"

namespace geoposed::simulate {
namespace {

bool in(const Range& r, double x) { return r.contains(x); }

void expect_within(const DeviceProfile& p, const DeviceDraw& d, double duration_s) {
  SCOPED_TRACE(p.name + " seed " + std::to_string(d.seed));
  EXPECT_EQ(d.profile, p.name);
  for (int i = 0; i < 3; ++i) {
    EXPECT_TRUE(in(p.hard_iron_uT, std::abs(d.hard_iron_uT[i]))) << d.hard_iron_uT.transpose();
    EXPECT_TRUE(in(p.accel_bias_mps2, std::abs(d.accel_bias_mps2[i])));
    EXPECT_TRUE(in(p.gyro_bias_rps, std::abs(d.gyro_bias_rps[i])));
  }
  EXPECT_TRUE(in(p.soft_iron, d.soft_iron_level));
  EXPECT_TRUE(d.soft_iron.isApprox(d.soft_iron.transpose(), 0.0));
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      EXPECT_LE(std::abs(d.soft_iron(i, j) - (i == j ? 1.0 : 0.0)),
                (i == j ? 1.0 : 0.5) * d.soft_iron_level + 1e-15);
  EXPECT_TRUE(in(p.mag_noise_uT, d.mag_noise_uT));
  for (const MagTransient& t : d.mag_transients) {
    EXPECT_GE(t.t_s, 0.0);
    EXPECT_LT(t.t_s, duration_s);
    EXPECT_TRUE(in(p.mag_transient_s, t.duration_s));
    EXPECT_NEAR(std::clamp(t.field_W.norm(), p.mag_transient_uT.lo, p.mag_transient_uT.hi),
                t.field_W.norm(), 1e-9);
  }
  if (p.mag_transients_per_min.hi == 0) {
    EXPECT_TRUE(d.mag_transients.empty());
  }
  bool part_known = false;
  for (const ImuPart& part : p.imu_parts)
    if (part.name == d.imu_part) {
      part_known = true;
      EXPECT_EQ(d.gyroscope_noise_density, part.gyroscope_noise_density);
      EXPECT_EQ(d.accelerometer_noise_density, part.accelerometer_noise_density);
    }
  EXPECT_TRUE(part_known) << d.imu_part;
  EXPECT_TRUE(in(p.imu_noise_factor, d.imu_noise_factor));
  EXPECT_TRUE(in(p.latency_ms, d.latency_ms));
  EXPECT_TRUE(in(p.vertical_ratio, d.vertical_ratio));
  EXPECT_TRUE(in(p.gm_tau_s, d.gm_tau_s));
  EXPECT_TRUE(in(p.multipath_fraction, d.multipath_fraction));
  bool set_known = false;
  for (const SentenceSetSpec& s : p.sentence_sets)
    if (s.name == d.sentence_set) {
      set_known = true;
      EXPECT_EQ(d.sentences.rmc, s.sentences.rmc);
      EXPECT_EQ(d.sentences.gga, s.sentences.gga);
      EXPECT_EQ(d.sentences.gsv, s.sentences.gsv);
    }
  EXPECT_TRUE(set_known) << d.sentence_set;
  if (d.sentence_set == "gga") {
    EXPECT_FALSE(d.sentences.gst);
  }
  EXPECT_TRUE(in(p.camera_yaw_deg, d.camera_yaw_deg));
  EXPECT_TRUE(in(p.camera_pitch_deg, d.camera_pitch_deg));
  bool roll_ok = p.camera_roll_steps_deg.empty() && in(p.camera_roll_deg, d.camera_roll_deg);
  for (double step : p.camera_roll_steps_deg)
    roll_ok = roll_ok || in(p.camera_roll_deg, d.camera_roll_deg - step);
  EXPECT_TRUE(roll_ok) << d.camera_roll_deg;
}

TEST(DeviceProfile, DrawsAreWithinTheRangesAndTheSameForTheSameSeed) {
  ASSERT_EQ(device_profiles().size(), 4u);
  for (const DeviceProfile& p : device_profiles())
    for (std::uint64_t seed = 1; seed <= 200; ++seed) {
      const DeviceDraw d = draw_device(p, seed, 180.0);
      expect_within(p, d, 180.0);
      EXPECT_EQ(device_json(d), device_json(draw_device(p, seed, 180.0)));
    }
}

TEST(DeviceProfile, DrawsSpreadOverTheRangesAndDifferBetweenSeeds) {
  for (const DeviceProfile& p : device_profiles()) {
    SCOPED_TRACE(p.name);
    double lo = 1e9, hi = 0;
    std::set<std::string> sets, parts, jsons;
    std::set<bool> gst, hard_iron_sign_x;
    std::size_t transients = 0;
    for (std::uint64_t seed = 1; seed <= 200; ++seed) {
      const DeviceDraw d = draw_device(p, seed, 180.0);
      for (int i = 0; i < 3; ++i) {
        lo = std::min(lo, std::abs(d.hard_iron_uT[i]));
        hi = std::max(hi, std::abs(d.hard_iron_uT[i]));
      }
      sets.insert(d.sentence_set);
      parts.insert(d.imu_part);
      if (d.sentence_set != "gga") gst.insert(d.sentences.gst);
      hard_iron_sign_x.insert(d.hard_iron_uT.x() > 0);
      transients += d.mag_transients.size();
      jsons.insert(device_json(d));
    }
    const double width = p.hard_iron_uT.hi - p.hard_iron_uT.lo;
    EXPECT_LT(lo, p.hard_iron_uT.lo + 0.05 * width);
    EXPECT_GT(hi, p.hard_iron_uT.hi - 0.05 * width);
    EXPECT_EQ(sets.size(), p.sentence_sets.size());
    EXPECT_EQ(parts.size(), p.imu_parts.size());
    EXPECT_EQ(gst.size(), 2u);
    EXPECT_EQ(hard_iron_sign_x.size(), 2u);
    EXPECT_EQ(jsons.size(), 200u);  // no two seeds draw the same device
    if (p.mag_transients_per_min.lo > 0) {
      // 1-4 per minute over 3 minutes: 600 to 2400 expected for 200 devices.
      EXPECT_GT(transients, 400u);
      EXPECT_LT(transients, 3000u);
    }
  }
  // The profiles differ where they should.
  EXPECT_LE(find_device_profile("phone").hard_iron_uT.hi, 2.0);
  EXPECT_GE(find_device_profile("car").hard_iron_uT.lo,
            find_device_profile("raw-iio").hard_iron_uT.lo);
}

TEST(DeviceProfile, UnknownNamesAreErrorsNamingTheKnownOnes) {
  try {
    find_device_profile("iphone");
    FAIL();
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("iphone"), std::string::npos);
    for (const char* n : {"raw-iio", "phone", "car", "random"})
      EXPECT_NE(m.find(n), std::string::npos);
  }
}

TEST(MagModel, TransientsRiseAndFallWithinTheirInterval) {
  MagConfig c;
  c.disturbances = false;
  c.noise_uT = 0;
  c.hard_iron_uT.setZero();
  c.transients = {{10.0, 4.0, Eigen::Vector3d(0, 20, 0)}};
  const Scene empty;
  MagModel mag(c, empty, 1);
  EXPECT_NEAR((mag.transient_W(12.0) - Eigen::Vector3d(0, 20, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR(mag.transient_W(11.0).y(), 10.0, 1e-9);
  EXPECT_EQ(mag.transient_W(9.99).norm(), 0.0);
  EXPECT_EQ(mag.transient_W(14.01).norm(), 0.0);
  TrajectoryState s;
  EXPECT_NEAR((mag.measure(0, s, 12.0).m_B - mag.measure(0, s, 0.0).m_B).norm(), 20.0, 1e-9);
}

// CSV rows as numbers (header skipped).
std::vector<std::vector<double>> read_csv(const std::filesystem::path& file) {
  std::vector<std::vector<double>> rows;
  std::istringstream in(geoposed::testing::read_file(file));
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream ls(line);
    std::string cell;
    while (std::getline(ls, cell, ',')) row.push_back(std::stod(cell));
    rows.push_back(row);
  }
  return rows;
}

std::uint64_t seed_with(const std::string& profile, const std::string& set, bool gst) {
  for (std::uint64_t seed = 1; seed < 1000; ++seed) {
    const DeviceDraw d = draw_device(find_device_profile(profile), seed, 15.0);
    if (d.sentence_set == set && d.sentences.gst == gst) return seed;
  }
  ADD_FAILURE() << "no seed draws " << set;
  return 0;
}

TEST(DeviceProfile, TheWrittenSessionCarriesTheDrawnDefects) {
  Scenario sc = testing::smoke_with("mag0: {rate_hz: 50, disturbances: false}");
  SimulateOptions o;
  o.duration_s = 15;
  o.camera = false;
  o.profile = "raw-iio";
  o.seed = 5;
  Simulator sim(sc, o);
  ASSERT_TRUE(sim.device());
  const DeviceDraw& d = *sim.device();
  geoposed::testing::TempDir dir;
  sim.write(dir.path());

  // Ground truth side: device.json is the drawn device.
  const auto j = nlohmann::json::parse(
      geoposed::testing::read_file(dir / "state_groundtruth_estimate0/device.json"));
  EXPECT_EQ(j["profile"], "raw-iio");
  EXPECT_EQ(j["seed"], 5);
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(j["mag0"]["hard_iron_uT"][i].get<double>(), d.hard_iron_uT[i]);

  // The raw magnetometer: its mean norm is off the local field, and what is off is the
  // drawn hard iron (through the drawn soft iron).
  const auto truth = read_csv(dir / "state_groundtruth_estimate0/data.csv");
  const auto mag = read_csv(dir / "mag0/data.csv");
  ASSERT_GT(mag.size(), 700u);
  const Eigen::Vector3d m_W = earth_field_W(sim.scenario().mag0);
  double norm_sum = 0, corrected_norm_sum = 0;
  Eigen::Vector3d residual_sum = Eigen::Vector3d::Zero();
  std::size_t k = 0;
  for (const auto& row : mag) {
    while (k + 1 < truth.size() &&
           std::abs(truth[k + 1][0] - row[0]) < std::abs(truth[k][0] - row[0]))
      ++k;
    ASSERT_LT(std::abs(truth[k][0] - row[0]), 2.6e6);
    const Eigen::Quaterniond q_WB(truth[k][4], truth[k][5], truth[k][6], truth[k][7]);
    const Eigen::Vector3d m_B(row[1], row[2], row[3]);
    norm_sum += m_B.norm();
    corrected_norm_sum += (d.soft_iron.inverse() * (m_B - d.hard_iron_uT)).norm();
    residual_sum += m_B - d.soft_iron * (q_WB.conjugate() * m_W);
  }
  const double n = static_cast<double>(mag.size());
  EXPECT_GT(std::abs(norm_sum / n - m_W.norm()), 3.0) << norm_sum / n;
  EXPECT_NEAR(corrected_norm_sum / n, m_W.norm(), 0.1);
  EXPECT_LT((residual_sum / n - d.hard_iron_uT).norm(), 0.1)
      << (residual_sum / n).transpose() << " vs " << d.hard_iron_uT.transpose();

  // The IMU starts with the drawn biases (truth columns 11-16: b_g, b_a).
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(truth[0][11 + i], d.gyro_bias_rps[i]);
    EXPECT_EQ(truth[0][14 + i], d.accel_bias_mps2[i]);
  }
  // session.yaml: the part's datasheet noise, nothing of the drawn defects.
  const std::string yaml = geoposed::testing::read_file(dir / "session.yaml");
  EXPECT_EQ(sim.metadata().calibration.imu0->gyroscope_noise_density, d.gyroscope_noise_density);
  EXPECT_EQ(yaml.find("hard_iron"), std::string::npos);
  EXPECT_EQ(yaml.find("raw-iio"), std::string::npos);
  // A raw part declares nothing of its biases (the filter assumes a raw part's spread).
  EXPECT_EQ(yaml.find("bias_sigma"), std::string::npos);
  EXPECT_FALSE(sim.metadata().calibration.imu0->gyroscope_bias_sigma);
}

// The default (calibrated) sensor declares its bias spread in session.yaml, as a
// datasheet would, no tighter than its draws; a scenario can declare other figures or
// none (null).
TEST(DeviceProfile, TheDefaultSensorDeclaresItsBiasSpreadAndAScenarioCanChangeIt) {
  SimulateOptions o;
  o.duration_s = 2;
  o.camera = false;
  {
    Simulator sim(testing::smoke_with(""), o);
    const ImuNoiseModel n = *sim.metadata().calibration.imu0;  // metadata() is a value
    ASSERT_TRUE(n.gyroscope_bias_sigma && n.accelerometer_bias_sigma);
    EXPECT_GE(*n.gyroscope_bias_sigma, sim.scenario().imu0.initial_gyro_bias_sigma);
    EXPECT_GE(*n.accelerometer_bias_sigma, sim.scenario().imu0.initial_accel_bias_sigma);
    geoposed::testing::TempDir dir;
    sim.write(dir.path());
    const SessionLayout read = open_session(dir.path());  // as a reader sees it
    EXPECT_EQ(read.metadata.calibration.imu0->gyroscope_bias_sigma, n.gyroscope_bias_sigma);
    EXPECT_EQ(read.metadata.calibration.imu0->accelerometer_bias_sigma,
              n.accelerometer_bias_sigma);
  }
  {
    Simulator sim(testing::smoke_with("imu0: {gyroscope_bias_sigma: 0.01, "
                                      "accelerometer_bias_sigma: null}"),
                  o);
    const ImuNoiseModel n = *sim.metadata().calibration.imu0;  // metadata() is a value
    EXPECT_EQ(n.gyroscope_bias_sigma, 0.01);
    EXPECT_FALSE(n.accelerometer_bias_sigma);
  }
}

TEST(DeviceProfile, TheReceiverSendsTheDrawnSentencesWithTheDrawnLatency) {
  struct Case {
    std::string set;
    bool gst;
    std::set<std::string> types;
  };
  for (const Case& c :
       {Case{"gga", false, {"GNGGA"}}, Case{"rmc-gga", true, {"GNRMC", "GNGGA", "GNGST"}},
        Case{"full", false, {"GNRMC", "GNVTG", "GNGGA", "GNGSA", "GPGSV", "GAGSV"}}}) {
    SCOPED_TRACE(c.set);
    SimulateOptions o;
    o.duration_s = 15;
    o.camera = false;
    o.profile = "raw-iio";
    o.seed = seed_with("raw-iio", c.set, c.gst);
    Simulator sim(testing::smoke(), o);
    geoposed::testing::TempDir dir;
    const SimulationResult r = sim.write(dir.path());
    std::set<std::string> types;
    for (const NmeaLine& l : r.nmea)
      if (!l.corrupt) types.insert(l.text.substr(1, 5));
    EXPECT_EQ(types, c.types);
    if (c.set != "gga") continue;
    // One line per epoch: its receive time is the epoch + the drawn latency (+-10 ms)
    // + the line's transfer time at 115200 baud (< 8 ms).
    ASSERT_EQ(r.nmea.size(), r.gnss_epochs.size());
    const double L = sim.device()->latency_ms;
    for (std::size_t i = 0; i < r.nmea.size(); ++i) {
      const double ms = (r.nmea[i].rx_ns - r.gnss_epochs[i].epoch_host_ns) * 1e-6;
      EXPECT_GE(ms, L - 10.0);
      EXPECT_LE(ms, L + 10.0 + 8.0);
    }
  }
}

TEST(GnssModel, MultipathOutliersHitTheDrawnFractionOfFixes) {
  Scenario sc = testing::smoke();
  sc.gnss0.outlier_fraction = 0.4;
  SimulateOptions o;
  o.duration_s = 60;
  o.camera = false;
  Simulator sim(sc, o);
  geoposed::testing::TempDir dir;
  const SimulationResult r = sim.write(dir.path());
  std::size_t fixes = 0, outliers = 0;
  double outlier_err = 0, clean_err = 0;
  for (const GnssEpochTruth& e : r.gnss_epochs) {
    if (e.quality == 0) continue;
    ++fixes;
    (e.outlier ? outlier_err : clean_err) += e.error_W.head<2>().norm();
    if (e.outlier) ++outliers;
  }
  ASSERT_GT(fixes, 250u);
  const double f = static_cast<double>(outliers) / static_cast<double>(fixes);
  EXPECT_GT(f, 0.3);
  EXPECT_LT(f, 0.5);
  // Outliers of 3-15 m: the mean horizontal error of those fixes is clearly larger.
  EXPECT_GT(outlier_err / outliers, clean_err / (fixes - outliers) + 3.0);
}

TEST(DeviceProfile, SameSeedSameBytes) {
  auto files = [](std::uint64_t seed) {
    SimulateOptions o;
    o.duration_s = 10;
    o.camera = false;
    o.profile = "car";
    o.seed = seed;
    Simulator sim(testing::smoke(), o);
    geoposed::testing::TempDir dir;
    sim.write(dir.path());
    std::map<std::string, std::string> f;
    for (const char* name : {"mag0/data.csv", "imu0/data.csv", "gnss0/nmea.txt", "session.yaml",
                             "state_groundtruth_estimate0/device.json"})
      f[name] = geoposed::testing::read_file(dir / name);
    return f;
  };
  const auto a = files(8), b = files(8), c = files(9);
  EXPECT_EQ(a, b);
  for (const auto& [name, text] : a)
    if (name != "session.yaml") {
      EXPECT_NE(text, c.at(name)) << name;
    }
}

}  // namespace
}  // namespace geoposed::simulate
