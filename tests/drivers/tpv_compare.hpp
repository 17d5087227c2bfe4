#pragma once
// Comparing TPV JSON lines (ours, gpsd's) field by field in the tests.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace geoposed::testing {

/// The JSON objects of `text`, one per line, keeping only those of class TPV.
inline std::vector<nlohmann::json> tpv_lines(const std::string& text) {
  std::vector<nlohmann::json> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    nlohmann::json j = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
    if (j.is_object() && j.value("class", "") == "TPV") out.push_back(std::move(j));
  }
  return out;
}

/// Expects the TPV fields both decoders must agree on to agree: mode, status, time, lat,
/// lon (1e-9 deg), altHAE, altMSL (1e-4 m). A field absent in the reference `b` must be
/// absent in `a`, except the altitudes: `a` (ours) may hold the previous epoch's altitude
/// in an epoch without GGA where gpsd writes none (docs/gnss.md, "held altitude").
inline void expect_same_tpv(const nlohmann::json& a, const nlohmann::json& b,
                            const std::string& where) {
  EXPECT_EQ(a.value("mode", -1), b.value("mode", -1)) << where;
  EXPECT_EQ(a.value("status", 1), b.value("status", 1)) << where;
  EXPECT_EQ(a.value("time", ""), b.value("time", "")) << where;
  for (const char* key : {"lat", "lon", "altHAE", "altMSL"}) {
    const double tol = key[0] == 'l' ? 1e-9 : 1e-4;
    const bool altitude = key[0] == 'a';
    if (altitude && a.contains(key) && !b.contains(key)) continue;
    ASSERT_EQ(a.contains(key), b.contains(key)) << where << " " << key;
    if (a.contains(key)) {
      EXPECT_NEAR(a[key].get<double>(), b[key].get<double>(), tol) << where << " " << key;
    }
  }
}

}  // namespace geoposed::testing
