// GNSS: NMEA formatting, and the written sentences decode to the antenna truth plus
// exactly the injected error. (The GGA fields are decoded minimally here, on purpose
// independently of the drivers' NMEA parser.)

#include <gtest/gtest.h>

#include "geoposed/drivers/nmea/epoch_assembler.hpp"

#include <cmath>
#include <limits>
#include <fstream>
#include <sstream>

#include "geoposed/drivers/nmea/writer.hpp"
#include "geoposed/simulate/simulator.hpp"
#include "temp_dir.hpp"
#include "test_scenarios.hpp"

namespace geoposed::simulate {
namespace {
using namespace drivers::nmea;  // the writer (and its checksum) under test

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string f;
  while (std::getline(ss, f, sep)) out.push_back(f);
  if (!s.empty() && s.back() == sep) out.push_back("");
  return out;
}

// "ddmm.mmmm" + hemisphere -> degrees.
double nmea_angle(const std::string& v, const std::string& hemi, int degree_digits) {
  const double deg = std::stod(v.substr(0, degree_digits));
  const double min = std::stod(v.substr(degree_digits));
  const double a = deg + min / 60.0;
  return (hemi == "S" || hemi == "W") ? -a : a;
}

TEST(NmeaWriter, ChecksumsAndFields) {
  EXPECT_EQ(nmea_checksum("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"), 0x47);
  EXPECT_TRUE(
      nmea_checksum_ok("$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47"));
  EXPECT_FALSE(
      nmea_checksum_ok("$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*48"));
  EXPECT_FALSE(nmea_checksum_ok("$GPGGA,123519,4807.038,N"));
  EXPECT_EQ(nmea_latitude(47.0707, 4), "4704.2420,N");
  EXPECT_EQ(nmea_longitude(-15.4395, 5), "01526.37000,W");
  // Rounding carries into the degrees instead of printing 60 minutes.
  EXPECT_EQ(nmea_latitude(46.9999999999, 5), "4700.00000,N");
  const UtcFields f = utc_fields(utc_ns_from_civil(2026, 6, 21, 10, 0, 1.204999));
  EXPECT_EQ(nmea_time(f), "100001.20");
  EXPECT_EQ(nmea_date(f), "210626");
  EXPECT_EQ(nmea_time(utc_fields(utc_ns_from_civil(2024, 2, 29, 23, 59, 59.996))), "000000.00");
  EXPECT_EQ(nmea_date(utc_fields(utc_ns_from_civil(2024, 2, 29, 23, 59, 59.996))), "010324");
}

struct GnssRun {
  SimulationResult result;
  std::vector<std::pair<TimestampNs, std::string>> file_lines;
};

GnssRun simulate_gnss(const std::string& gnss_yaml, double duration, std::uint64_t seed = 3) {
  Scenario s = testing::smoke_with(gnss_yaml);
  SimulateOptions o;
  o.seed = seed;
  o.duration_s = duration;
  o.camera = false;
  Simulator sim(s, o);
  geoposed::testing::TempDir dir;
  GnssRun run;
  run.result = sim.write(dir.path());
  std::ifstream in(dir / "gnss0/nmea.txt", std::ios::binary);
  std::string line;
  while (std::getline(in, line)) {
    const std::size_t sp = line.find(' ');
    run.file_lines.emplace_back(std::stoll(line.substr(0, sp)), line.substr(sp + 1));
  }
  return run;
}

TEST(GnssModel, GgaDecodesToTheAntennaTruthPlusTheInjectedError) {
  for (const char* receiver : {"consumer", "sbas", "rtk"}) {
    SCOPED_TRACE(receiver);
    const GnssRun run =
        simulate_gnss(std::string("gnss0: {receiver: ") + receiver +
                          ", rate_hz: 5, corrupt_fraction: 0.05, p_imu_antenna: [0, 0.1, 0]}",
                      30.0);
    const SimulationResult& r = run.result;
    ASSERT_EQ(run.file_lines.size(), r.nmea.size());
    // Checksums: every good line verifies, every corrupted one does not.
    std::size_t corrupt = 0;
    for (std::size_t i = 0; i < r.nmea.size(); ++i) {
      EXPECT_EQ(run.file_lines[i].second, r.nmea[i].text);
      EXPECT_EQ(nmea_checksum_ok(r.nmea[i].text), !r.nmea[i].corrupt) << r.nmea[i].text;
      corrupt += r.nmea[i].corrupt;
      if (i > 0) {
        EXPECT_GE(run.file_lines[i].first, run.file_lines[i - 1].first);
      }
    }
    EXPECT_EQ(corrupt, r.nmea_corrupt);
    EXPECT_GT(corrupt, 0u);
    // Each good GGA against its epoch.
    const EnuFrame enu(testing::smoke().origin);
    const bool rtk = std::string(receiver) == "rtk";
    const double tol_deg = 0.5 * std::pow(10.0, rtk ? -7 : -5) / 60.0 + 1e-12;
    const double tol_alt = 0.5 * std::pow(10.0, rtk ? -3 : -1) + 1e-9;
    std::size_t checked = 0;
    for (const NmeaLine& l : r.nmea) {
      if (l.corrupt || l.text.rfind("$GNGGA,", 0) != 0) continue;
      const std::vector<std::string> f = split(l.text.substr(0, l.text.find('*')), ',');
      ASSERT_GE(f.size(), 15u);
      // Find the epoch by its UTC time field.
      const GnssEpochTruth* e = nullptr;
      for (const GnssEpochTruth& x : r.gnss_epochs)
        if (nmea_time(utc_fields(x.utc_ns)) == f[1]) e = &x;
      ASSERT_NE(e, nullptr) << l.text;
      EXPECT_EQ(std::stoi(f[6]), e->quality);
      // Receive latency after the epoch: 50-150 ms plus the serial transfer.
      EXPECT_GE(l.rx_ns - e->epoch_host_ns, 50'000'000);
      EXPECT_LE(l.rx_ns - e->epoch_host_ns, 180'000'000);
      if (e->quality == 0) {
        EXPECT_EQ(f[2], "");
        continue;
      }
      const double lat = nmea_angle(f[2], f[3], 2), lon = nmea_angle(f[4], f[5], 3);
      const double h = std::stod(f[9]) + std::stod(f[11]);  // MSL + geoid separation
      const Geodetic expected = enu.to_geodetic(e->p_WA_true + e->error_W);
      EXPECT_NEAR(lat, expected.latitude_deg, tol_deg);
      EXPECT_NEAR(lon, expected.longitude_deg, tol_deg);
      EXPECT_NEAR(h, expected.height_m, tol_alt);
      ++checked;
    }
    EXPECT_GT(checked, 100u);
    // RMC speed and GST sigmas of the same epochs.
    std::size_t rmc = 0, gst = 0;
    for (const NmeaLine& l : r.nmea) {
      if (l.corrupt) continue;
      const std::vector<std::string> f = split(l.text.substr(0, l.text.find('*')), ',');
      const GnssEpochTruth* e = nullptr;
      for (const GnssEpochTruth& x : r.gnss_epochs)
        if (f.size() > 1 && nmea_time(utc_fields(x.utc_ns)) == f[1]) e = &x;
      if (f[0] == "$GNRMC" && e && e->quality > 0) {
        const double knots =
            (e->v_WA_true + e->velocity_error_W).head<2>().norm() / (1852.0 / 3600);
        EXPECT_NEAR(std::stod(f[7]), knots, 0.0005 + 1e-9);
        EXPECT_EQ(f[2], "A");
        ++rmc;
      } else if (f[0] == "$GNRMC" && e) {
        EXPECT_EQ(f[2], "V");
      }
      if (f[0] == "$GNGST" && e) {
        EXPECT_NEAR(std::stod(f[6]), e->sigma_lat_m, 0.0005 + 1e-9);
        EXPECT_NEAR(std::stod(f[7]), e->sigma_lon_m, 0.0005 + 1e-9);
        EXPECT_NEAR(std::stod(f[8]), e->sigma_alt_m, 0.0005 + 1e-9);
        ++gst;
      }
    }
    EXPECT_GT(rmc, 100u);
    EXPECT_GT(gst, 100u);
  }
}

TEST(GnssModel, TheProjectsNmeaDecoderGivesBackTruthPlusInjectedError) {
  // The same check through the real decoder (drivers' EpochAssembler), as replay sees it.
  const GnssRun run = simulate_gnss(
      "gnss0: {receiver: consumer, rate_hz: 5, corrupt_fraction: 0.05, p_imu_antenna: [0, 0.1, 0]}",
      30.0);
  const SimulationResult& r = run.result;
  drivers::nmea::EpochAssembler assembler;
  std::vector<GnssFix> fixes;
  for (const NmeaLine& l : r.nmea) assembler.add_sentence(NmeaSentence{l.rx_ns, l.text}, fixes);
  assembler.flush(fixes);
  EXPECT_EQ(assembler.parser_stats().rejected(), r.nmea_corrupt);  // exactly the corrupt lines
  const EnuFrame enu(testing::smoke().origin);
  const double tol_deg = 0.5e-5 / 60.0 + 1e-12;  // 5 decimals of minutes
  std::size_t checked = 0, held = 0;
  double last_own_height = std::numeric_limits<double>::quiet_NaN();
  for (const GnssFix& fix : fixes) {
    const GnssEpochTruth* e = nullptr;
    for (const GnssEpochTruth& x : r.gnss_epochs)
      if (x.utc_ns % (86400LL * 1'000'000'000LL) == fix.utc_time_of_day_ns) e = &x;
    ASSERT_NE(e, nullptr);
    EXPECT_EQ(static_cast<int>(fix.quality), e->quality);
    if (!fix.has_position()) continue;
    const Geodetic expected = enu.to_geodetic(e->p_WA_true + e->error_W);
    EXPECT_NEAR(fix.position.latitude_deg, expected.latitude_deg, tol_deg);
    EXPECT_NEAR(fix.position.longitude_deg, expected.longitude_deg, tol_deg);
    // An epoch whose GGA was corrupted has RMC's position only: no height of its own. The
    // decoder holds the last 3D epoch's height for up to 2.5 s (flagged altitude_held,
    // docs/gnss.md), else it has none; it never invents one.
    if (fix.height_known && fix.altitude_held) {
      EXPECT_EQ(fix.position.height_m, last_own_height);
      ++held;
    } else if (fix.height_known) {
      EXPECT_NEAR(fix.position.height_m, expected.height_m, 0.05 + 1e-9);
      last_own_height = fix.position.height_m;
    } else {
      EXPECT_TRUE(std::isnan(fix.position.height_m));
    }
    ++checked;
  }
  EXPECT_GT(checked, 100u);
  EXPECT_GT(held, 0u);  // 5 % of the lines are corrupt: some epochs lost their GGA
}

TEST(GnssModel, AntennaTruthIsTheBodyPoseTimesTheLeverArm) {
  Scenario s = testing::smoke_with(
      "gnss0: {receiver: consumer, rate_hz: 2, p_imu_antenna: [0.1, 0.3, -0.2]}");
  SimulateOptions o;
  o.duration_s = 10;
  o.camera = false;
  Simulator sim(s, o);
  geoposed::testing::TempDir dir;
  const SimulationResult r = sim.write(dir.path());
  ASSERT_EQ(r.gnss_epochs.size(), 20u);
  for (const GnssEpochTruth& e : r.gnss_epochs) {
    const double t = to_seconds(e.epoch_host_ns - sim.host_start_ns());
    const TrajectoryState st = sim.trajectory().state(t);
    EXPECT_LT((e.p_WA_true - (st.p_WB + st.q_WB * Eigen::Vector3d(0.1, 0.3, -0.2))).norm(), 1e-9);
    EXPECT_EQ(e.utc_ns % 500'000'000, 0);  // epochs on whole multiples of the period
  }
}

TEST(GnssModel, ErrorMagnitudesOutagesAndReportedSigmasPerReceiverClass) {
  struct Stats {
    double rms_h = 0, mean_sigma = 0;
    int fixes = 0, outages = 0, fixed = 0, float_ = 0;
  };
  auto stats = [](const SimulationResult& r, double outage_from, double outage_to, TimestampNs t0) {
    Stats s;
    for (const GnssEpochTruth& e : r.gnss_epochs) {
      const double t = to_seconds(e.epoch_host_ns - t0);
      if (e.quality == 0) {
        ++s.outages;
        continue;
      }
      EXPECT_FALSE(t >= outage_from && t < outage_to) << "fix during the outage at " << t;
      ++s.fixes;
      s.fixed += e.quality == 4;
      s.float_ += e.quality == 5;
      s.rms_h += e.error_W.head<2>().squaredNorm();
      s.mean_sigma += std::hypot(e.sigma_lat_m, e.sigma_lon_m);
      // Reported sigmas track the error but are not it.
      EXPECT_NE(std::hypot(e.sigma_lat_m, e.sigma_lon_m), e.error_W.head<2>().norm());
    }
    s.rms_h = std::sqrt(s.rms_h / std::max(s.fixes, 1));
    s.mean_sigma /= std::max(s.fixes, 1);
    return s;
  };
  const std::string outage = ", outages: [{t_s: 20, duration_s: 10}]";
  Scenario consumer = testing::smoke_with("gnss0: {receiver: consumer, rate_hz: 1" + outage + "}");
  Scenario rtk = testing::smoke_with(
      "gnss0: {receiver: rtk, rate_hz: 1, rtk_float_after_outage_s: 15" + outage + "}");
  SimulateOptions o;
  o.duration_s = 120;
  o.camera = false;
  geoposed::testing::TempDir d1, d2;
  Simulator sc(consumer, o), sr(rtk, o);
  const SimulationResult rc = sc.write(d1.path()), rr = sr.write(d2.path());
  const Stats c = stats(rc, 20, 30, sc.host_start_ns()), k = stats(rr, 20, 30, sr.host_start_ns());
  EXPECT_GE(c.outages, 10);
  EXPECT_GT(c.rms_h, 0.5);  // consumer: metres
  EXPECT_LT(c.rms_h, 15.0);
  EXPECT_GT(c.mean_sigma, 0.3 * c.rms_h);
  EXPECT_LT(c.mean_sigma, 3.0 * c.rms_h);
  EXPECT_GE(k.float_, 15);  // float after the outage
  EXPECT_GT(k.fixed, 40);   // the rest: float while >= 2 satellites are NLOS near facades
  double fixed_rms = 0;
  int n = 0;
  for (const GnssEpochTruth& e : rr.gnss_epochs)
    if (e.quality == 4) {
      fixed_rms += e.error_W.head<2>().squaredNorm();
      ++n;
    }
  EXPECT_LT(std::sqrt(fixed_rms / n), 0.05);  // RTK fixed: centimetres
}

}  // namespace
}  // namespace geoposed::simulate
