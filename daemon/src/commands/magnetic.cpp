// `geoposed magnetic LAT LON [HEIGHT] [--date YYYY-MM-DD] [--json]`: the World Magnetic
// Model at a point (../shared/spec/cli.md): declination, inclination and intensity, as the
// fusion uses them for true north where nothing else gives the declination.

#include <fmt/format.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>

#include "cli/conventions.hpp"
#include "commands.hpp"
#include "geoposed/core/magnetic_model.hpp"

namespace geoposed::commands {
namespace {

struct MagneticOptions {
  double latitude_deg = 0.0, longitude_deg = 0.0, height_m = 0.0;
  std::string date;  ///< YYYY-MM-DD; empty: today (UTC)
  bool json = false;
};

struct CivilDate {
  int year = 0;
  unsigned month = 0, day = 0;
};

/// YYYY-MM-DD as a valid civil date, or nothing.
std::optional<CivilDate> parse_date(const std::string& s) {
  static const std::regex kDate(R"(^(\d{4})-(\d{2})-(\d{2})$)");
  std::smatch m;
  if (!std::regex_match(s, m, kDate)) return std::nullopt;
  const CivilDate d{std::stoi(m[1]), static_cast<unsigned>(std::stoi(m[2])),
                    static_cast<unsigned>(std::stoi(m[3]))};
  const std::chrono::year_month_day ymd{std::chrono::year{d.year}, std::chrono::month{d.month},
                                        std::chrono::day{d.day}};
  if (!ymd.ok()) return std::nullopt;
  return d;
}

CivilDate today_utc() {
  const auto now = std::chrono::floor<std::chrono::days>(std::chrono::system_clock::now());
  const std::chrono::year_month_day ymd{now};
  return {static_cast<int>(ymd.year()), static_cast<unsigned>(ymd.month()),
          static_cast<unsigned>(ymd.day())};
}

int run_magnetic(const MagneticOptions& o) {
  CivilDate date = today_utc();
  if (!o.date.empty()) {
    const std::optional<CivilDate> d = parse_date(o.date);
    if (!d) {
      std::cerr << fmt::format("geoposed magnetic: --date: '{}' is not a date YYYY-MM-DD\n", o.date);
      return cli::kUsage;
    }
    date = *d;
  }
  const MagneticFieldModel model = MagneticFieldModel::wmm2025();
  const double year = decimal_year(date.year, static_cast<int>(date.month), static_cast<int>(date.day));
  const MagneticElements e = model.field({o.latitude_deg, o.longitude_deg, o.height_m}, year);
  if (!e.in_validity_period)
    std::cerr << fmt::format(
        "geoposed magnetic: {:04}-{:02}-{:02} is outside {}'s validity ({:.1f} to {:.1f}); the "
        "secular variation is extrapolated\n",
        date.year, date.month, date.day, model.name(), model.valid_from(), model.valid_until());
  if (o.json) {
    nlohmann::ordered_json j;
    j["model"] = model.name();
    j["date"] = fmt::format("{:04}-{:02}-{:02}", date.year, date.month, date.day);
    j["decimal_year"] = year;
    j["latitude_deg"] = o.latitude_deg;
    j["longitude_deg"] = o.longitude_deg;
    j["height_m"] = o.height_m;
    j["declination_deg"] = e.declination_deg;
    j["inclination_deg"] = e.inclination_deg;
    j["total_intensity_nT"] = e.total_intensity_nT;
    j["horizontal_intensity_nT"] = e.horizontal_intensity_nT;
    j["north_nT"] = e.b_ENU_nT.y();
    j["east_nT"] = e.b_ENU_nT.x();
    j["down_nT"] = -e.b_ENU_nT.z();
    j["in_validity_period"] = e.in_validity_period;
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << fmt::format(
        "{} at {:.6f}, {:.6f}, {:.1f} m on {:04}-{:02}-{:02}: declination {:.2f} deg ({}), "
        "inclination {:.2f} deg, total intensity {:.1f} nT (horizontal {:.1f} nT)\n",
        model.name(), o.latitude_deg, o.longitude_deg, o.height_m, date.year, date.month,
        date.day, std::abs(e.declination_deg), e.declination_deg >= 0 ? "east" : "west",
        e.inclination_deg, e.total_intensity_nT, e.horizontal_intensity_nT);
  }
  return cli::kOk;
}

}  // namespace

void register_magnetic(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<MagneticOptions>();
  CLI::App* cmd = app.add_subcommand(
      "magnetic",
      "The World Magnetic Model (WMM2025, compiled in) at a point: declination, inclination, "
      "intensity");
  cmd->add_option("LAT", o->latitude_deg, "Latitude [deg], WGS84")
      ->required()
      ->check(CLI::Range(-90.0, 90.0));
  cmd->add_option("LON", o->longitude_deg, "Longitude [deg], east positive")
      ->required()
      ->check(CLI::Range(-360.0, 360.0));
  cmd->add_option("HEIGHT", o->height_m, "Height above the WGS84 ellipsoid [m] (default 0)")
      ->check(CLI::Range(-10000.0, 1000000.0));
  cmd->add_option("--date", o->date, "Date YYYY-MM-DD (UTC; default today)");
  cmd->add_flag("--json", o->json, "Print one JSON object");
  cmd->callback([o, &exit_code] { exit_code = run_magnetic(*o); });
}

}  // namespace geoposed::commands
