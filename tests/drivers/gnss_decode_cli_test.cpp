// `geoposed gnss decode` as a program: output format, stdin, errors, and side by side
// with gpsd's own decoder `gpsdecode` (Debian gpsd-clients) on the same input.

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "nmea_test_util.hpp"
#include "run.hpp"
#include "temp_dir.hpp"
#include "tpv_compare.hpp"

namespace geoposed::testing {
namespace {

const std::string kSession = std::string(GEOPOSED_DRIVERS_TEST_DATA) + "/session_nmea.txt";

/// The raw sentences of an nmea.txt (receive times cut off), CRLF-terminated as a
/// receiver sends them.
std::string raw_nmea(const std::string& nmea_txt) {
  std::istringstream in(nmea_txt);
  std::string line, out;
  while (std::getline(in, line)) {
    const std::size_t sp = line.find(' ');
    out += line.substr(sp + 1) + "\r\n";
  }
  return out;
}

TEST(GnssDecodeCli, SessionFile) {
  const RunResult r = run({GEOPOSED_BINARY, "gnss", "decode", kSession});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto fixes = tpv_lines(r.out);
  ASSERT_EQ(fixes.size(), 24u);
  for (const auto& f : fixes) {
    EXPECT_EQ(f["class"], "TPV");
    EXPECT_EQ(f["mode"], 3);
    EXPECT_TRUE(f.contains("rx_time_ns"));
    EXPECT_TRUE(f.contains("eph"));
  }
  EXPECT_EQ(fixes[0]["time"], "2024-06-13T23:59:57.000Z");
  EXPECT_EQ(fixes[0]["status"], 2);                          // SBAS
  EXPECT_FALSE(fixes[12].contains("status"));                // autonomous: gpsd leaves status out
  EXPECT_EQ(fixes[15]["time"], "2024-06-14T00:00:00.000Z");  // date rollover
  EXPECT_NEAR(fixes[0]["lat"].get<double>(), 47.0706, 1e-9);
  EXPECT_NEAR(fixes[0]["altHAE"].get<double>(), 353.8 + 47.6, 1e-9);
  EXPECT_NEAR(fixes[0]["speed"].get<double>(), 1.5, 1e-3);
  // The 6th epoch lost its GGA to a bad checksum: position from RMC, the altitude held
  // from the 5th epoch (1 s before).
  EXPECT_EQ(fixes[5]["mode"], 3);
  EXPECT_EQ(fixes[5]["altHAE"], fixes[4]["altHAE"]);
  EXPECT_NE(r.err.find("4 malformed"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("bad_checksum=2"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("24 fixes"), std::string::npos) << r.err;
}

TEST(GnssDecodeCli, StdinRawSentences) {
  const std::string raw = raw_nmea(read_file(kSession));
  const RunResult r = run({GEOPOSED_BINARY, "gnss", "decode", "-"}, raw);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto fixes = tpv_lines(r.out);
  ASSERT_EQ(fixes.size(), 24u);
  EXPECT_FALSE(fixes[0].contains("rx_time_ns"));
  // Same fixes as from the timestamped file.
  const auto stamped = tpv_lines(run({GEOPOSED_BINARY, "gnss", "decode", kSession}).out);
  for (std::size_t i = 0; i < fixes.size(); ++i)
    expect_same_tpv(fixes[i], stamped[i], "fix " + std::to_string(i));
}

TEST(GnssDecodeCli, ErrorsNameTheirCause) {
  RunResult r = run({GEOPOSED_BINARY, "gnss", "decode", "/nonexistent/nmea.txt"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("/nonexistent/nmea.txt"), std::string::npos);
  r = run({GEOPOSED_BINARY, "gnss", "decode", "--end-of-epoch", "XYZ", kSession});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("XYZ"), std::string::npos);
  // Binary junk: no fix, no crash, counted.
  std::string junk;
  for (int i = 0; i < 5000; ++i) junk.push_back(static_cast<char>((i * 7919) % 256));
  r = run({GEOPOSED_BINARY, "gnss", "decode", "-"}, junk);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.out.empty());
  EXPECT_NE(r.err.find("malformed"), std::string::npos);
  // -v names the line.
  r = run({GEOPOSED_BINARY, "gnss", "decode", "-v", kSession});
  EXPECT_NE(r.err.find("session_nmea.txt:54: bad_checksum"), std::string::npos) << r.err;
}

TEST(GnssDecodeCli, EndOfEpochOption) {
  const RunResult r = run({GEOPOSED_BINARY, "gnss", "decode", "--end-of-epoch", "GST", kSession});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(tpv_lines(r.out).size(), 24u);
}

/// Runs both decoders on `raw` and compares every fix gpsd reports (gpsd may skip the
/// first epochs while it learns the receiver's reporting cycle, and may report an epoch
/// twice: the last report of a time is its final word).
void compare_with_gpsdecode(const std::string& raw, std::size_t min_matches) {
  if (!std::filesystem::exists("/usr/bin/gpsdecode"))
    FAIL() << "/usr/bin/gpsdecode is missing: scripts/setup installs gpsd-clients; run it";
  const RunResult ref = run({"/usr/bin/gpsdecode", "-j"}, raw);
  ASSERT_EQ(ref.exit_code, 0) << ref.err;
  const RunResult ours = run({GEOPOSED_BINARY, "gnss", "decode", "-"}, raw);
  ASSERT_EQ(ours.exit_code, 0) << ours.err;
  std::map<std::string, nlohmann::json> gpsd_by_time;
  for (const auto& j : tpv_lines(ref.out))
    if (j.contains("time")) gpsd_by_time[j["time"]] = j;
  std::size_t matched = 0;
  for (const auto& j : tpv_lines(ours.out)) {
    auto it = gpsd_by_time.find(j.value("time", ""));
    if (it == gpsd_by_time.end()) continue;
    expect_same_tpv(j, it->second, "at " + it->first);
    ++matched;
  }
  EXPECT_GE(matched, min_matches) << "gpsdecode:\n" << ref.out << "\nours:\n" << ours.out;
  EXPECT_GE(matched + 2, gpsd_by_time.size());
}

TEST(GnssDecodeCli, MatchesGpsdecodeOnSession) {
  compare_with_gpsdecode(raw_nmea(read_file(kSession)), 20);
}

/// Epochs of GGA + GSA + RMC (u-blox 6 field layout) at 1 Hz, 2024-06-13 10:35:10 on.
std::string quality_epochs(const std::vector<int>& qualities, int two_d_epoch, int no_sep_epoch) {
  std::string raw;
  for (int i = 0; i < static_cast<int>(qualities.size()); ++i) {
    char t[32], lat[32];
    std::snprintf(t, sizeof t, "1035%02d.00", 10 + i);
    std::snprintf(lat, sizeof lat, "4807.%03d", 100 * i);
    const bool two_d = i == two_d_epoch;
    const std::string alt = two_d ? ",,M," : ",545.4,M,";
    const std::string sep = i == no_sep_epoch ? ",M,," : "46.9,M,,";
    raw += with_checksum(std::string("GPGGA,") + t + "," + lat + ",N,01131.000,E," +
                         std::to_string(qualities[i]) + ",08,0.9" + alt + sep) +
           "\r\n";
    raw += with_checksum(std::string("GPGSA,A,") + (two_d ? "2" : "3") +
                         ",04,05,,09,12,,,24,,,,,2.5,1.3,2.1") +
           "\r\n";
    raw += with_checksum(std::string("GPRMC,") + t + ",A," + lat +
                         ",N,01131.000,E,022.4,084.4,130624,003.1,W,A") +
           "\r\n";
  }
  return raw;
}

TEST(GnssDecodeCli, MatchesGpsdecodeOnFixQualities) {
  // GPS, DGPS, RTK fixed, RTK float, dead reckoning: gpsd status absent, 2, 3, 4, 5.
  compare_with_gpsdecode(quality_epochs({1, 1, 2, 4, 5, 6, 1, 2, 4, 1}, -1, -1), 8);
}

TEST(GnssDecodeCli, DocumentedDifferencesFromGpsdecode) {
  // docs/gnss.md, "Differences from gpsd": observed with gpsd 3.22.
  if (!std::filesystem::exists("/usr/bin/gpsdecode"))
    FAIL() << "/usr/bin/gpsdecode is missing: scripts/setup installs gpsd-clients; run it";
  const std::string raw = quality_epochs({1, 1, 1, 1, 1, 1}, 3, 4);
  std::map<std::string, nlohmann::json> gpsd, ours;
  for (const auto& j : tpv_lines(run({"/usr/bin/gpsdecode", "-j"}, raw).out)) gpsd[j["time"]] = j;
  for (const auto& j : tpv_lines(run({GEOPOSED_BINARY, "gnss", "decode", "-"}, raw).out))
    ours[j["time"]] = j;
  const std::string t2d = "2024-06-13T10:35:13.000Z", tsep = "2024-06-13T10:35:14.000Z";
  ASSERT_TRUE(gpsd.count(t2d) && gpsd.count(tsep) && ours.count(t2d) && ours.count(tsep));
  // 1. GSA says 2D and GGA has no altitude: we report mode 2 as the receiver does.
  EXPECT_EQ(ours[t2d]["mode"], 2);
  EXPECT_FALSE(ours[t2d].contains("altHAE"));
  EXPECT_FALSE(gpsd[t2d].contains("altHAE"));
  // 2. No geoid separation sent: gpsd fills it from its own geoid table, we from EGM96:
  //    altMSL the same, altHAE within the models' difference.
  ASSERT_TRUE(ours[tsep].contains("altHAE"));
  EXPECT_NEAR(ours[tsep]["altHAE"].get<double>(), gpsd[tsep]["altHAE"].get<double>(), 2.0);
  EXPECT_NEAR(ours[tsep]["altMSL"].get<double>(), gpsd[tsep]["altMSL"].get<double>(), 1e-9);
  EXPECT_NEAR(ours[tsep]["lat"].get<double>(), gpsd[tsep]["lat"].get<double>(), 1e-9);
}

TEST(GnssDecodeCli, DocumentedDifferenceGgaPositionOverAFinerRmc) {
  // docs/gnss.md, difference 2: GGA, then an RMC of the same epoch with more decimals.
  // gpsd 3.22 reports the last sentence's position (RMC's); we report GGA's.
  if (!std::filesystem::exists("/usr/bin/gpsdecode"))
    FAIL() << "/usr/bin/gpsdecode is missing: scripts/setup installs gpsd-clients; run it";
  std::string raw;
  for (int i = 0; i < 4; ++i) {
    const std::string t = "1035" + std::to_string(10 + i) + ".00";
    raw += with_checksum("GPGGA," + t + ",4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,") +
           "\r\n";
    raw += with_checksum("GPRMC," + t +
                         ",A,4807.0381234,N,01131.0004321,E,022.4,084.4,130624,003.1,W,A") +
           "\r\n";
  }
  std::map<std::string, nlohmann::json> gpsd, ours;
  for (const auto& j : tpv_lines(run({"/usr/bin/gpsdecode", "-j"}, raw).out)) gpsd[j["time"]] = j;
  for (const auto& j : tpv_lines(run({GEOPOSED_BINARY, "gnss", "decode", "-"}, raw).out))
    ours[j["time"]] = j;
  const std::string t = "2024-06-13T10:35:12.000Z";
  ASSERT_TRUE(gpsd.count(t) && ours.count(t));
  EXPECT_NEAR(ours[t]["lat"].get<double>(), 48 + 7.038 / 60, 1e-9);
  EXPECT_NEAR(gpsd[t]["lat"].get<double>(), 48 + 7.0381234 / 60, 1e-9);
}

}  // namespace
}  // namespace geoposed::testing
