// EpochAssembler: the epoch rule, date handling, mode/quality/status, covariance source,
// host time, and that malformed lines never produce or alter a fix.

#include "geoposed/drivers/nmea/epoch_assembler.hpp"
#include "geoposed/drivers/nmea/geoid.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "nmea_test_util.hpp"

namespace geoposed::drivers::nmea {
namespace {

using testing::with_checksum;

constexpr std::int64_t kSec = 1'000'000'000LL;

struct Feeder {
  EpochAssembler assembler;
  std::vector<GnssFix> fixes;
  TimestampNs rx = 1'000 * kSec;
  explicit Feeder(EpochAssemblerConfig c = {}) : assembler(c) {}
  void line(const std::string& text, DurationNs dt = 10'000'000) {
    rx += dt;
    assembler.add_sentence(NmeaSentence{rx, text}, fixes);
  }
  void body(const std::string& b, DurationNs dt = 10'000'000) { line(with_checksum(b), dt); }
  void flush() { assembler.flush(fixes); }
};

std::string tstr(int hh, int mm, double ss) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%02d%02d%05.2f", hh, mm, ss);
  return buf;
}

/// One u-blox-ordered epoch: RMC, VTG, GGA, GSA, GST.
void epoch(Feeder& f, const std::string& t, const std::string& date, int quality = 1,
           bool gst = true) {
  f.body("GPRMC," + t + ",A,4717.11437,N,00833.91522,E,0.004,77.52," + date + ",,,A", 300'000'000);
  f.body("GPVTG,77.52,T,,M,0.004,N,0.008,K,A");
  f.body("GPGGA," + t + ",4717.11399,N,00833.91590,E," + std::to_string(quality) +
         ",08,1.01,499.6,M,48.0,M,,");
  f.body("GPGSA,A,3,23,29,07,08,09,18,26,28,,,,,1.94,1.18,1.54");
  if (gst) f.body("GPGST," + t + ",1.8,,,,1.7,1.3,2.2");
}

TEST(EpochAssembler, TickCompletesAnIdleEpochOnlyAfterTheIdleTime) {
  EpochAssemblerConfig c;
  c.idle_complete_ns = 100'000'000;
  Feeder f(c);
  epoch(f, "092725.00", "091202");
  f.assembler.tick(f.rx + 50'000'000, f.fixes);  // 50 ms after the last sentence: not yet
  EXPECT_TRUE(f.fixes.empty());
  f.assembler.tick(f.rx + 150'000'000, f.fixes);  // 150 ms: complete
  ASSERT_EQ(f.fixes.size(), 1u);
  EXPECT_EQ(f.fixes[0].utc_time_of_day_ns, (9 * 3600 + 27 * 60 + 25) * kSec);
  f.assembler.tick(f.rx + 900'000'000, f.fixes);  // nothing in progress: nothing more
  EXPECT_EQ(f.fixes.size(), 1u);
  // The next epoch is assembled as usual, and the same fix comes out as without ticks.
  epoch(f, "092726.00", "091202");
  f.flush();
  ASSERT_EQ(f.fixes.size(), 2u);
  EXPECT_EQ(f.assembler.stats().epochs, 2u);
  EXPECT_EQ(f.assembler.stats().late_sentences, 0u);
}

TEST(EpochAssembler, TickWithoutIdleConfigNeverCompletes) {
  Feeder f;
  epoch(f, "092725.00", "091202");
  f.assembler.tick(f.rx + 10 * kSec, f.fixes);
  EXPECT_TRUE(f.fixes.empty());
}

TEST(EpochAssembler, EpochCompletesWhenTimeChanges) {
  Feeder f;
  epoch(f, "092725.00", "091202");
  EXPECT_TRUE(f.fixes.empty());  // nothing yet: the epoch may go on
  epoch(f, "092726.00", "091202");
  ASSERT_EQ(f.fixes.size(), 1u);
  f.flush();
  ASSERT_EQ(f.fixes.size(), 2u);
  const GnssFix& x = f.fixes[0];
  EXPECT_EQ(x.mode, GnssFixMode::k3D);
  EXPECT_EQ(x.quality, GnssQuality::kGps);
  EXPECT_NEAR(x.position.latitude_deg, 47 + 17.11399 / 60, 1e-12);  // GGA wins over RMC
  EXPECT_DOUBLE_EQ(*x.altitude_msl_m, 499.6);
  EXPECT_TRUE(x.height_known);
  EXPECT_DOUBLE_EQ(x.position.height_m, 499.6 + 48.0);
  EXPECT_EQ(*x.utc_unix_ns, 1039426045LL * kSec);  // 2002-12-09T09:27:25Z
  EXPECT_EQ(x.utc_time_of_day_ns, (9 * 3600 + 27 * 60 + 25) * kSec);
  EXPECT_NEAR(*x.speed_mps, 0.004 * 1852 / 3600, 1e-12);
  EXPECT_DOUBLE_EQ(*x.track_deg, 77.52);
  EXPECT_DOUBLE_EQ(*x.hdop, 1.18);
  EXPECT_DOUBLE_EQ(*x.vdop, 1.54);
  EXPECT_EQ(*x.satellites_used, 8);
  EXPECT_EQ(x.cov_source, CovarianceSource::kGst);
  EXPECT_NEAR((*x.cov_enu)(0, 0), 1.3 * 1.3, 1e-12);
  EXPECT_NEAR((*x.cov_enu)(1, 1), 1.7 * 1.7, 1e-12);
  EXPECT_EQ(f.assembler.stats().epochs, 2u);
}

TEST(EpochAssembler, ConfiguredEndOfEpochCompletesAtOnce) {
  EpochAssemblerConfig c;
  c.end_of_epoch = SentenceType::kGst;
  Feeder f(c);
  epoch(f, "092725.00", "091202");
  ASSERT_EQ(f.fixes.size(), 1u);
  // A timed sentence of the completed epoch arriving late is dropped, not a second fix.
  f.body("GPZDA,092725.00,09,12,2002,00,00");
  f.flush();
  EXPECT_EQ(f.fixes.size(), 1u);
  EXPECT_EQ(f.assembler.stats().late_sentences, 1u);
}

TEST(EpochAssembler, DateRolloverAtMidnightWithoutRmc) {
  Feeder f;
  f.body("GPZDA,235959.00,31,12,2023,00,00");
  f.body("GPGGA,235959.00,4717.11399,N,00833.91590,E,1,08,1.01,499.6,M,48.0,M,,");
  f.body("GPGGA,000000.00,4717.11399,N,00833.91590,E,1,08,1.01,499.6,M,48.0,M,,");
  f.body("GPGGA,000001.00,4717.11399,N,00833.91590,E,1,08,1.01,499.6,M,48.0,M,,");
  f.flush();
  ASSERT_EQ(f.fixes.size(), 3u);
  const std::int64_t jan1_2024 = 1704067200LL * kSec;
  EXPECT_EQ(*f.fixes[0].utc_unix_ns, jan1_2024 - kSec);
  EXPECT_EQ(*f.fixes[1].utc_unix_ns, jan1_2024);
  EXPECT_EQ(*f.fixes[2].utc_unix_ns, jan1_2024 + kSec);
}

TEST(EpochAssembler, DateFromAVoidRmcOrAZdaOfItsOwnEpoch) {
  const std::int64_t day = days_since_epoch(UtcDate{2005, 7, 26});
  // A void RMC with a time: no fix, but the date dates the GGA-only epochs after it.
  Feeder f;
  f.body("GPRMC,151605.053,V,,,,,,,260705,,");
  f.body("GPGGA,151606.000,3519.9046,N,13640.2631,E,1,04,2.2,80.4,M,35.9,M,,0000");
  f.body("GPGGA,151607.000,3519.9046,N,13640.2631,E,1,04,2.2,80.4,M,35.9,M,,0000");
  f.flush();
  ASSERT_EQ(f.fixes.size(), 3u);
  EXPECT_EQ(f.fixes[0].mode, GnssFixMode::kNoFix);
  ASSERT_TRUE(f.fixes[1].utc_unix_ns);
  EXPECT_EQ(*f.fixes[1].utc_unix_ns, (day * 86400 + 15 * 3600 + 16 * 60 + 6) * kSec);
  // A void RMC without a time joins the GGA's epoch and dates it.
  Feeder g;
  g.body("GPGGA,151606.000,3519.9046,N,13640.2631,E,1,04,2.2,80.4,M,35.9,M,,0000");
  g.body("GPRMC,,V,,,,,,,260705,,");
  g.flush();
  ASSERT_EQ(g.fixes.size(), 1u);
  ASSERT_TRUE(g.fixes[0].utc_unix_ns);
  EXPECT_EQ(*g.fixes[0].utc_unix_ns, (day * 86400 + 15 * 3600 + 16 * 60 + 6) * kSec);
  // A ZDA at its own time (before the epoch it announces).
  Feeder z;
  z.body("GPZDA,151605.00,26,07,2005,00,00");
  z.body("GPGGA,151606.000,3519.9046,N,13640.2631,E,1,04,2.2,80.4,M,35.9,M,,0000");
  z.flush();
  ASSERT_EQ(z.fixes.size(), 2u);
  ASSERT_TRUE(z.fixes[1].utc_unix_ns);
  EXPECT_EQ(*z.fixes[1].utc_unix_ns, (day * 86400 + 15 * 3600 + 16 * 60 + 6) * kSec);
}

TEST(EpochAssembler, NoDateNoTimeInFixButTimeOfDay) {
  Feeder f;
  f.body("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,");
  f.flush();
  ASSERT_EQ(f.fixes.size(), 1u);
  EXPECT_FALSE(f.fixes[0].utc_unix_ns);
  EXPECT_EQ(f.fixes[0].utc_time_of_day_ns, (12 * 3600 + 35 * 60 + 19) * kSec);
}

TEST(EpochAssembler, WeekRolloverFloorMovesOldDatesForward) {
  EpochAssemblerConfig c;
  c.week_rollover_floor = UtcDate{2019, 4, 7};
  Feeder f(c);
  // A receiver with the 2019 rollover bug reports 1999-08-28 for 2019-04-13.
  f.body("GPRMC,120000.00,A,4717.11437,N,00833.91522,E,0.0,0.0,280899,,,A");
  f.flush();
  ASSERT_EQ(f.fixes.size(), 1u);
  EXPECT_EQ(*f.fixes[0].utc_unix_ns, (days_since_epoch(UtcDate{2019, 4, 13}) * 86400 + 12 * 3600) * kSec);
  EXPECT_EQ(f.assembler.stats().week_rollover_fixed, 1u);
}

TEST(EpochAssembler, QualityAndModes) {
  struct Case {
    int gga_quality;
    GnssQuality quality;
  };
  for (const Case c :
       {Case{1, GnssQuality::kGps}, Case{2, GnssQuality::kDgps}, Case{4, GnssQuality::kRtkFixed},
        Case{5, GnssQuality::kRtkFloat}, Case{6, GnssQuality::kEstimated}}) {
    Feeder f;
    epoch(f, "092725.00", "091202", c.gga_quality);
    f.flush();
    ASSERT_EQ(f.fixes.size(), 1u);
    EXPECT_EQ(f.fixes[0].quality, c.quality) << c.gga_quality;
    EXPECT_EQ(f.fixes[0].mode, GnssFixMode::k3D);
  }
  {  // GGA quality 0: no fix even though the RMC says A.
    Feeder f;
    epoch(f, "092725.00", "091202", 0);
    f.flush();
    EXPECT_EQ(f.fixes[0].mode, GnssFixMode::kNoFix);
    EXPECT_FALSE(f.fixes[0].has_position());
    EXPECT_FALSE(f.fixes[0].cov_enu);
    EXPECT_FALSE(f.fixes[0].speed_mps);
  }
  {  // GSA fix type 2 wins: a 2D fix, no height.
    Feeder f;
    f.body("GPGGA,092725.00,4717.11399,N,00833.91590,E,1,03,2.5,499.6,M,48.0,M,,");
    f.body("GPGSA,A,2,23,29,07,,,,,,,,,,2.8,2.5,1.0");
    f.flush();
    EXPECT_EQ(f.fixes[0].mode, GnssFixMode::k2D);
  }
  {  // RMC only: 2D (no altitude), quality from the NMEA 2.3 mode indicator.
    Feeder f;
    f.body("GPRMC,083559.00,A,4717.11437,N,00833.91522,E,0.004,77.52,091202,,,D");
    f.flush();
    EXPECT_EQ(f.fixes[0].mode, GnssFixMode::k2D);
    EXPECT_EQ(f.fixes[0].quality, GnssQuality::kDgps);
    EXPECT_FALSE(f.fixes[0].height_known);
    EXPECT_TRUE(std::isnan(f.fixes[0].position.height_m));
  }
  {  // RMC void: no fix.
    Feeder f;
    f.body("GPRMC,090033.000,V,3957.088,N,08259.335,W,0.0,0.0,220600,0.0,E");
    f.flush();
    EXPECT_EQ(f.fixes[0].mode, GnssFixMode::kNoFix);
  }
  {  // GNS only: best mode character across systems ("FR" -> RTK fixed).
    Feeder f;
    f.line("$GNGNS,014035.00,4332.69262,S,17235.48549,E,RR,13,0.9,25.63,11.24,,*70");
    f.line("$GPGNS,014035.00,,,,,,8,,,,1.0,23*76");
    f.flush();
    ASSERT_EQ(f.fixes.size(), 1u);
    EXPECT_EQ(f.fixes[0].quality, GnssQuality::kRtkFixed);
    EXPECT_EQ(f.fixes[0].mode, GnssFixMode::k3D);
    EXPECT_NEAR(f.fixes[0].position.height_m, 25.63 + 11.24, 1e-9);
  }
}

TEST(EpochAssembler, GeoidSeparationMissingComesFromEgm96) {
  const auto n = egm96_separation_m(47.2852332, 8.5652650);
  ASSERT_TRUE(n) << egm96_unavailable_reason();
  EXPECT_NEAR(*n, 47.6, 1.0);  // Zurich: the receivers' own tables say 47-48 m
  Feeder f;
  f.body("GPGGA,092725.00,4717.11399,N,00833.91590,E,1,08,1.01,499.6,M,,M,,");
  f.flush();
  const GnssFix& x = f.fixes[0];
  EXPECT_EQ(x.mode, GnssFixMode::k3D);
  EXPECT_DOUBLE_EQ(*x.altitude_msl_m, 499.6);
  ASSERT_TRUE(x.geoid_separation_m);
  EXPECT_TRUE(x.geoid_separation_modelled);
  EXPECT_NEAR(*x.geoid_separation_m, *n, 1e-6);  // at the parsed position
  EXPECT_TRUE(x.height_known);
  EXPECT_NEAR(x.position.height_m, 499.6 + *n, 1e-6);
  // A sent separation is used as sent.
  Feeder g;
  g.body("GPGGA,092725.00,4717.11399,N,00833.91590,E,1,08,1.01,499.6,M,48.0,M,,");
  g.flush();
  EXPECT_FALSE(g.fixes[0].geoid_separation_modelled);
  EXPECT_DOUBLE_EQ(g.fixes[0].position.height_m, 547.6);
}

TEST(EpochAssembler, GeoidModelOffMeansHeightUnknown) {
  EpochAssemblerConfig c;
  c.geoid_model = false;
  Feeder f(c);
  f.body("GPGGA,092725.00,4717.11399,N,00833.91590,E,1,08,1.01,499.6,M,,M,,");
  f.flush();
  EXPECT_EQ(f.fixes[0].mode, GnssFixMode::k3D);
  EXPECT_FALSE(f.fixes[0].height_known);
  EXPECT_FALSE(f.fixes[0].geoid_separation_m);
}

TEST(EpochAssembler, AltitudeHeldUpToTwoMissedGgasAt1Hz) {
  // i.Trek style (gpsd's iTrek.log): some seconds have RMC only.
  Feeder f;
  const std::string rmc = ",A,4717.11399,N,00833.91590,E,0.1,90.0,270705,,";
  f.body("GPGGA,045851.000,4717.11399,N,00833.91590,E,1,04,2.2,80.4,M,48.0,M,,0000");
  f.body("GPRMC,045851.000" + rmc);
  f.body("GPRMC,045852.000" + rmc);  // held: 1 s after the GGA
  f.body("GPRMC,045853.000" + rmc);  // held: 2 s after it
  f.body("GPRMC,045854.000" + rmc);  // 3 s: too old, 2D
  f.body("GPGSA,A,3,09,05,14,26,,,,,,,,,2.9,2.2,1.9");  // GSA 3D, but no height: 2D
  f.flush();
  ASSERT_EQ(f.fixes.size(), 4u);
  EXPECT_EQ(f.fixes[0].mode, GnssFixMode::k3D);
  EXPECT_FALSE(f.fixes[0].altitude_held);
  for (int i : {1, 2}) {
    EXPECT_EQ(f.fixes[i].mode, GnssFixMode::k3D) << i;
    EXPECT_TRUE(f.fixes[i].altitude_held) << i;
    EXPECT_DOUBLE_EQ(*f.fixes[i].altitude_msl_m, 80.4);
    EXPECT_DOUBLE_EQ(f.fixes[i].position.height_m, 128.4);
  }
  EXPECT_EQ(f.fixes[3].mode, GnssFixMode::k2D);
  EXPECT_FALSE(f.fixes[3].altitude_msl_m);
}

TEST(EpochAssembler, DaysSinceEpochIsTheProlepticGregorianCalendar) {
  EXPECT_EQ(days_since_epoch(UtcDate{1970, 1, 1}), 0);
  EXPECT_EQ(days_since_epoch(UtcDate{2000, 3, 1}), 11017);
  EXPECT_EQ(days_since_epoch(UtcDate{1969, 12, 31}), -1);
  EXPECT_EQ(days_since_epoch(UtcDate{2026, 6, 21}), 1782000000LL / 86400);
  EXPECT_EQ(days_since_epoch(UtcDate{2024, 3, 1}) - days_since_epoch(UtcDate{2024, 2, 28}), 2);
}

TEST(EpochAssembler, DopCovarianceWithoutGst) {
  Feeder f;
  epoch(f, "092725.00", "091202", 2, /*gst=*/false);
  f.flush();
  const GnssFix& x = f.fixes[0];
  EXPECT_EQ(x.cov_source, CovarianceSource::kDop);
  const double uere = UereTable{}.dgps_m;
  EXPECT_NEAR((*x.cov_enu)(0, 0), 1.18 * 1.18 * uere * uere / 2, 1e-12);
  EXPECT_NEAR((*x.cov_enu)(2, 2), 1.54 * 1.54 * uere * uere, 1e-12);
}

TEST(EpochAssembler, SkyViewFromGsvWithUsedFlags) {
  Feeder f;
  f.body("GPGGA,092725.00,4717.11399,N,00833.91590,E,1,08,1.01,499.6,M,48.0,M,,");
  f.line("$GPGSA,A,3,23,29,07,08,09,18,26,28,,,,,1.94,1.18,1.54*0D");
  f.line("$GPGSV,3,1,10,23,38,230,44,29,71,156,47,07,29,116,41,08,09,081,36*7F");
  f.body("GLGSV,1,1,02,23,10,100,30,70,21,234,");
  f.flush();
  const auto& sky = f.fixes[0].satellites;
  ASSERT_EQ(sky.size(), 6u);
  EXPECT_EQ(sky[0].prn, 23);
  EXPECT_TRUE(sky[0].used);
  EXPECT_EQ(*sky[1].elevation_deg, 71);
  // GLONASS 23 is not GPS 23: the GP GSA does not mark it used.
  EXPECT_EQ(std::string(sky[4].talker), "GL");
  EXPECT_FALSE(sky[4].used);
  EXPECT_FALSE(sky[5].snr_dbhz);
}

TEST(EpochAssembler, MalformedLinesChangeNothing) {
  Feeder clean, noisy;
  epoch(clean, "092725.00", "091202");
  clean.flush();
  noisy.line("\x01\x02garbage\xff");
  noisy.line("$GPGGA,092725.00,4717.11399,N,00833.91590,E,1,08,1.01,999.6,M,48.0,M,,*00");
  epoch(noisy, "092725.00", "091202");
  noisy.line("$GPGGA,092725.00,4717.1");
  noisy.flush();
  ASSERT_EQ(noisy.fixes.size(), 1u);
  EXPECT_EQ(noisy.fixes[0].position.latitude_deg, clean.fixes[0].position.latitude_deg);
  EXPECT_EQ(*noisy.fixes[0].altitude_msl_m, 499.6);
  EXPECT_EQ(noisy.assembler.parser_stats().rejected(), 3u);
}

TEST(EpochAssembler, UntimedSentencesBeforeFirstTimeJoinThatEpoch) {
  Feeder f;
  f.line("$GPGSA,A,3,23,29,07,08,09,18,26,28,,,,,1.94,1.18,1.54*0D");
  f.body("GPGGA,092725.00,4717.11399,N,00833.91590,E,1,08,1.01,499.6,M,48.0,M,,");
  f.flush();
  ASSERT_EQ(f.fixes.size(), 1u);
  EXPECT_DOUBLE_EQ(*f.fixes[0].vdop, 1.54);
  // Untimed leftovers at the end produce no fix.
  f.line("$GPHDT,274.07,T*03");
  f.flush();
  EXPECT_EQ(f.fixes.size(), 1u);
  EXPECT_EQ(f.assembler.stats().untimed_discarded, 1u);
}

TEST(EpochAssembler, HostTimeFromPpsAndFromReceiveTimes) {
  Feeder f;
  // Epoch 09:27:25.00; its second's PPS edge at host 1000.5 s, sentences from 1000.8 s.
  f.assembler.add_pps(PpsEdge{1000 * kSec + 500'000'000, 0});
  f.rx = 1000 * kSec + 500'000'000;
  epoch(f, "092725.00", "091202");
  f.assembler.add_pps(PpsEdge{1001 * kSec + 500'000'000, 1});
  f.rx = 1001 * kSec + 500'000'000;
  epoch(f, "092726.00", "091202");
  // No PPS for the third epoch: the receive-time model takes over, using the latency
  // PPS measured (300 ms from edge to the first sentence's last byte here).
  f.rx = 1002 * kSec + 500'000'000;
  epoch(f, "092727.00", "091202");
  f.flush();
  ASSERT_EQ(f.fixes.size(), 3u);
  EXPECT_EQ(f.fixes[0].time_source, GnssTimeSource::kPps);
  EXPECT_EQ(f.fixes[0].t_ns, 1000 * kSec + 500'000'000);
  EXPECT_EQ(f.fixes[1].t_ns, 1001 * kSec + 500'000'000);
  EXPECT_EQ(f.fixes[2].time_source, GnssTimeSource::kReceiveTime);
  EXPECT_EQ(f.fixes[2].t_ns, 1002 * kSec + 500'000'000);
}

TEST(EpochAssembler, EndlessEpochStaysBounded) {
  // A receiver without fix that repeats GSA/GSV and never sends a time: nothing grows.
  Feeder f;
  for (int i = 0; i < 20000; ++i) {
    f.line("$GPGSA,A,3,23,29,07,08,09,18,26,28,,,,,1.94,1.18,1.54*0D");
    f.line("$GPGSV,3,1,10,23,38,230,44,29,71,156,47,07,29,116,41,08,09,081,36*7F");
  }
  f.body("GPGGA,092725.00,4717.11399,N,00833.91590,E,1,,1.01,499.6,M,48.0,M,,");
  f.flush();
  ASSERT_EQ(f.fixes.size(), 1u);
  EXPECT_EQ(*f.fixes[0].satellites_used, 8);  // counted from the GSA, once
  EXPECT_EQ(f.fixes[0].satellites.size(), 4u);
}

TEST(EpochAssembler, Deterministic) {
  auto run = [] {
    Feeder f;
    for (int s = 0; s < 20; ++s) epoch(f, tstr(9, 27, s), "091202");
    f.flush();
    return f.fixes;
  };
  const auto a = run(), b = run();
  ASSERT_EQ(a.size(), 20u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].t_ns, b[i].t_ns);
    EXPECT_EQ(*a[i].utc_unix_ns, *b[i].utc_unix_ns);
  }
}

}  // namespace
}  // namespace geoposed::drivers::nmea
