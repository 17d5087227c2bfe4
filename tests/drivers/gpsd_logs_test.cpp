// Golden tests on gpsd's own regression logs (tests/data/gpsd, BSD, see its README):
// `geoposed gnss decode` beside gpsd 3.22's decoder (`gpsdecode -j`) on the same file.
//
// A gpsd position report (mode 2 or 3) agrees when we report a fix at the same UTC time
// of day with the same mode, lat/lon within 1e-7 degrees (1 cm), altMSL within 1 mm where
// gpsd gives one, and altHAE within 2 m (gpsd's geoid table is not EGM96: docs/gnss.md).
// Dates are compared modulo 1024 GPS weeks: gpsd 3.22 moves dates older than its own
// release forward by 1024 weeks (a week-rollover guess); we keep the receiver's date.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "run.hpp"
#include "tpv_compare.hpp"

namespace geoposed::testing {
namespace {

const std::string kLogs = GEOPOSED_GPSD_LOGS;

std::string sentences_of(const std::string& path) {
  std::ifstream in(path);
  std::string line, out;
  while (std::getline(in, line))
    if (!line.empty() && line[0] != '#') out += line + "\n";
  return out;
}

/// "2005-07-27T04:58:51.000Z" -> (days since 1970, ms of day); nullopt without a time.
std::optional<std::pair<long, long>> day_and_ms(const nlohmann::json& j) {
  if (!j.contains("time")) return std::nullopt;
  const std::string t = j["time"];
  int Y, M, D, h, m, s, ms;
  if (std::sscanf(t.c_str(), "%d-%d-%dT%d:%d:%d.%dZ", &Y, &M, &D, &h, &m, &s, &ms) != 7)
    return std::nullopt;
  using namespace std::chrono;
  const long days = sys_days(year(Y) / M / D).time_since_epoch().count();
  return std::make_pair(days, ((h * 60L + m) * 60L + s) * 1000L + ms);
}

struct Agreement {
  std::size_t gpsd_fixes = 0, agree = 0, ours_3d = 0, ours_3d_with_hae = 0, dates_differ = 0;
  double max_hae_diff = 0.0;
  std::vector<std::string> disagreements;
};

Agreement compare(const std::string& log) {
  const std::string raw = sentences_of(kLogs + "/" + log);
  Agreement a;
  const RunResult ref = run({"/usr/bin/gpsdecode", "-j"}, raw);
  const RunResult ours = run({GEOPOSED_BINARY, "gnss", "decode", "-"}, raw);
  EXPECT_EQ(ref.exit_code, 0) << ref.err;
  EXPECT_EQ(ours.exit_code, 0) << ours.err;
  std::map<long, nlohmann::json> by_tod;  // our fixes by ms of day
  for (const auto& j : tpv_lines(ours.out)) {
    if (j.value("mode", 0) == 3) {
      ++a.ours_3d;
      if (j.contains("altHAE")) ++a.ours_3d_with_hae;
    }
    if (auto t = day_and_ms(j)) by_tod[t->second] = j;
  }
  std::map<long, nlohmann::json> gpsd;  // the last report of a time is gpsd's final word
  for (const auto& j : tpv_lines(ref.out))
    if (j.value("mode", 0) >= 2)
      if (auto t = day_and_ms(j)) gpsd[t->second] = j;
  for (const auto& [tod, g] : gpsd) {
    ++a.gpsd_fixes;
    auto it = by_tod.find(tod);
    std::string why;
    if (it == by_tod.end()) {
      why = "no fix of ours";
    } else {
      const nlohmann::json& o = it->second;
      const long dd = day_and_ms(g)->first - day_and_ms(o)->first;
      if (dd != 0 && dd != 7168) why += " date";
      if (dd == 7168) ++a.dates_differ;
      if (o.value("mode", 0) != g.value("mode", 0)) why += " mode";
      for (const char* k : {"lat", "lon"})
        if (!o.contains(k) || std::fabs(o[k].get<double>() - g[k].get<double>()) > 1e-7)
          why += std::string(" ") + k;
      if (g.contains("altMSL") &&
          (!o.contains("altMSL") ||
           std::fabs(o["altMSL"].get<double>() - g["altMSL"].get<double>()) > 1e-3))
        why += " altMSL";
      if (g.contains("altHAE")) {
        if (!o.contains("altHAE")) {
          why += " altHAE";
        } else {
          const double d = std::fabs(o["altHAE"].get<double>() - g["altHAE"].get<double>());
          a.max_hae_diff = std::max(a.max_hae_diff, d);
          if (d > 2.0) why += " altHAE";
        }
      }
    }
    if (why.empty())
      ++a.agree;
    else
      a.disagreements.push_back(g.value("time", "") + ":" + why);
  }
  std::printf("gpsd log %-14s gpsd fixes %3zu, agreeing %3zu (%.1f %%), our 3D fixes with altHAE "
              "%zu/%zu, max |altHAE - gpsd's| %.2f m, dates +1024 weeks at gpsd %zu\n",
              log.c_str(), a.gpsd_fixes, a.agree,
              a.gpsd_fixes ? 100.0 * a.agree / a.gpsd_fixes : 0.0, a.ours_3d_with_hae, a.ours_3d,
              a.max_hae_diff, a.dates_differ);
  for (const auto& d : a.disagreements) std::printf("  differs at %s\n", d.c_str());
  return a;
}

class GpsdLogs : public ::testing::TestWithParam<const char*> {};

TEST_P(GpsdLogs, AgreesWithGpsdOnAtLeast95PercentAndEvery3DFixHasAltHae) {
  if (!std::filesystem::exists("/usr/bin/gpsdecode"))
    FAIL() << "/usr/bin/gpsdecode is missing: scripts/setup installs gpsd-clients; run it";
  const Agreement a = compare(GetParam());
  ASSERT_GE(a.gpsd_fixes, 5u);
  EXPECT_GE(static_cast<double>(a.agree), 0.95 * static_cast<double>(a.gpsd_fixes));
  EXPECT_GT(a.ours_3d, 0u);
  EXPECT_EQ(a.ours_3d_with_hae, a.ours_3d);
}

INSTANTIATE_TEST_SUITE_P(Logs, GpsdLogs, ::testing::Values("garmin38.log", "iTrek.log"),
                         [](const auto& info) {
                           std::string n = info.param;
                           return n.substr(0, n.find('.'));
                         });

}  // namespace
}  // namespace geoposed::testing
