#include "geoposed/drivers/nmea/epoch_assembler.hpp"

#include "geoposed/drivers/nmea/geoid.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

namespace geoposed::drivers::nmea {
namespace {

constexpr std::int64_t kDayNs = 86400LL * 1'000'000'000LL;
constexpr std::int64_t kHalfDayNs = kDayNs / 2;
/// How old a held altitude may be: two missed GGAs at 1 Hz, with margin.
constexpr std::int64_t kHoldAltitudeNs = 2'500'000'000LL;

/// NMEA 4.11 GNSS system id of a talker (GSA field 18): 1 GPS, 2 GLONASS, 3 Galileo,
/// 4 BeiDou, 5 QZSS, 6 NavIC; 0 for GN and unknown talkers.
int system_of(Talker t) {
  switch (t) {
    case Talker::kGP:
      return 1;
    case Talker::kGL:
      return 2;
    case Talker::kGA:
      return 3;
    case Talker::kGB:
    case Talker::kBD:
      return 4;
    case Talker::kGQ:
      return 5;
    case Talker::kGI:
      return 6;
    default:
      return 0;
  }
}

GnssQuality quality_of_gga(int q) {
  switch (q) {
    case 0:
      return GnssQuality::kInvalid;
    case 1:
      return GnssQuality::kGps;
    case 2:
      return GnssQuality::kDgps;
    case 3:
      return GnssQuality::kPps;
    case 4:
      return GnssQuality::kRtkFixed;
    case 5:
      return GnssQuality::kRtkFloat;
    case 6:
      return GnssQuality::kEstimated;
    case 7:
      return GnssQuality::kManual;
    case 8:
      return GnssQuality::kSimulation;
    default:
      return GnssQuality::kDgps;  // 9: WAAS/SBAS on some receivers
  }
}

/// NMEA mode indicator (RMC, VTG, GNS per system) to quality; 0 for "no indicator".
GnssQuality quality_of_mode(char m) {
  switch (m) {
    case 'A':
      return GnssQuality::kGps;
    case 'D':
      return GnssQuality::kDgps;
    case 'P':
      return GnssQuality::kPps;
    case 'R':
      return GnssQuality::kRtkFixed;
    case 'F':
      return GnssQuality::kRtkFloat;
    case 'E':
      return GnssQuality::kEstimated;
    case 'M':
      return GnssQuality::kManual;
    case 'S':
      return GnssQuality::kSimulation;
    default:
      return GnssQuality::kInvalid;
  }
}

/// Rank of a quality for choosing the best of several GNS mode characters.
int rank(GnssQuality q) {
  switch (q) {
    case GnssQuality::kRtkFixed:
      return 8;
    case GnssQuality::kRtkFloat:
      return 7;
    case GnssQuality::kDgps:
      return 6;
    case GnssQuality::kPps:
      return 5;
    case GnssQuality::kGps:
      return 4;
    case GnssQuality::kEstimated:
      return 3;
    case GnssQuality::kManual:
      return 2;
    case GnssQuality::kSimulation:
      return 1;
    default:
      return 0;
  }
}

}  // namespace

std::int64_t days_since_epoch(const UtcDate& d) {
  using namespace std::chrono;
  return sys_days(year(d.year) / d.month / d.day).time_since_epoch().count();
}

EpochAssembler::EpochAssembler(EpochAssemblerConfig config)
    : config_(config), parser_(config.parser), clock_(config.clock) {}

void EpochAssembler::add_pps(const PpsEdge& edge) { clock_.add_pps(edge); }

ParseResult EpochAssembler::add_line(std::string_view text, TimestampNs rx_ns,
                                     std::vector<GnssFix>& out) {
  ParseResult r = parser_.parse(text);
  if (r.status == ParseStatus::kDecoded) add_decoded(r.sentence, rx_ns, out);
  return r;
}

void EpochAssembler::add_decoded(const Sentence& s, TimestampNs rx_ns, std::vector<GnssFix>& out) {
  const std::optional<std::int64_t> tod = s.time_of_day_ns();
  if (tod) {
    if (epoch_.tod_ns && *epoch_.tod_ns != *tod) complete(out);
    if (!epoch_.tod_ns && last_completed_tod_ && *last_completed_tod_ == *tod) {
      ++stats_.late_sentences;
      return;
    }
    epoch_.tod_ns = tod;
  }
  if (!epoch_.any) epoch_.first_rx = rx_ns;
  epoch_.any = true;
  epoch_.last_rx = rx_ns;

  Epoch& e = epoch_;
  switch (s.type()) {
    case SentenceType::kGga:
      if (!e.gga) e.gga = std::get<Gga>(s.data);
      break;
    case SentenceType::kGns: {
      // Multi-constellation receivers send GN (combined, with position) plus GP/GL...
      // ones without; keep the first one that has a position.
      const Gns& g = std::get<Gns>(s.data);
      if (!e.gns || (!e.gns->latitude_deg && g.latitude_deg)) e.gns = g;
      break;
    }
    case SentenceType::kRmc:
      if (!e.rmc) e.rmc = std::get<Rmc>(s.data);
      break;
    case SentenceType::kGst:
      if (!e.gst) e.gst = std::get<Gst>(s.data);
      break;
    case SentenceType::kVtg:
      if (!e.vtg) e.vtg = std::get<Vtg>(s.data);
      break;
    case SentenceType::kZda:
      if (!e.zda) e.zda = std::get<Zda>(s.data);
      break;
    case SentenceType::kHdt:
      e.hdt = std::get<Hdt>(s.data);
      break;
    case SentenceType::kGsa: {
      const Gsa& g = std::get<Gsa>(s.data);
      e.gsa_fix_type = std::max(e.gsa_fix_type, g.fix_type);
      if (!e.pdop && !e.hdop && !e.vdop) {
        e.pdop = g.pdop;
        e.hdop = g.hdop;
        e.vdop = g.vdop;
      }
      const int system = g.system_id ? *g.system_id : system_of(s.talker);
      // Deduplicated, so an epoch that never ends (a receiver repeating one time of day,
      // or sending no time at all) cannot grow without bound.
      for (int i = 0; i < g.prn_count; ++i) {
        const std::pair<int, int> key(system, g.prns[i]);
        if (std::find(e.used.begin(), e.used.end(), key) == e.used.end()) e.used.push_back(key);
      }
      break;
    }
    case SentenceType::kGsv: {
      const Gsv& g = std::get<Gsv>(s.data);
      for (int i = 0; i < g.satellite_count; ++i) {
        const Gsv::Satellite& in = g.satellites[i];
        auto same = [&](const GnssSatellite& x) {
          return x.prn == in.prn && x.talker[0] == s.talker_id[0] && x.talker[1] == s.talker_id[1];
        };
        auto it = std::find_if(e.sky.begin(), e.sky.end(), same);
        if (it != e.sky.end()) {
          // Same satellite on another signal (NMEA 4.11): keep the strongest.
          if (in.snr_dbhz && (!it->snr_dbhz || *in.snr_dbhz > *it->snr_dbhz))
            it->snr_dbhz = in.snr_dbhz;
          continue;
        }
        GnssSatellite sat;
        sat.talker[0] = s.talker_id[0];
        sat.talker[1] = s.talker_id[1];
        sat.prn = in.prn;
        sat.elevation_deg = in.elevation_deg;
        sat.azimuth_deg = in.azimuth_deg;
        sat.snr_dbhz = in.snr_dbhz;
        e.sky.push_back(sat);
      }
      break;
    }
  }
  if (config_.end_of_epoch && s.type() == *config_.end_of_epoch && epoch_.tod_ns) complete(out);
}

void EpochAssembler::tick(TimestampNs now, std::vector<GnssFix>& out) {
  if (!config_.idle_complete_ns || !epoch_.tod_ns) return;
  if (now - epoch_.last_rx > *config_.idle_complete_ns) complete(out);
}

void EpochAssembler::flush(std::vector<GnssFix>& out) {
  if (epoch_.tod_ns) {
    complete(out);
  } else if (epoch_.any) {
    ++stats_.untimed_discarded;
    epoch_ = Epoch{};
  }
}

void EpochAssembler::complete(std::vector<GnssFix>& out) {
  out.push_back(build(epoch_));
  ++stats_.epochs;
  last_completed_tod_ = epoch_.tod_ns;
  // Reset, keeping the vectors' capacity.
  std::vector<std::pair<int, int>> used = std::move(epoch_.used);
  used.clear();
  epoch_ = Epoch{};
  epoch_.used = std::move(used);
}

GnssFix EpochAssembler::build(Epoch& e) {
  GnssFix fix;
  const std::int64_t tod = *e.tod_ns;
  fix.utc_time_of_day_ns = tod;
  fix.rx_ns = e.last_rx;

  // Date: from the sentences, else carried over from the previous epoch.
  std::optional<UtcDate> date;
  if (e.rmc && e.rmc->date && e.rmc->time_of_day_ns) date = e.rmc->date;
  if (e.zda) date = e.zda->date;
  // A void RMC without a time (cold start: "$GPRMC,,V,,,,,,,260705,,") still carries the
  // receiver's date: it dates the epoch it joins when no date is known at all.
  if (!date && !last_day_ && e.rmc && e.rmc->date && !e.rmc->time_of_day_ns) date = e.rmc->date;
  std::optional<std::int64_t> day;
  if (date) {
    day = days_since_epoch(*date);
    if (config_.week_rollover_floor) {
      const UtcDate& f = *config_.week_rollover_floor;
      const std::int64_t floor_day = days_since_epoch(f);
      bool moved = false;
      while (*day < floor_day) *day += 7168, moved = true;
      if (moved) ++stats_.week_rollover_fixed;
    }
  } else if (last_day_) {
    day = *last_day_;
    if (tod < last_tod_ - kHalfDayNs) ++*day;  // wrapped past midnight
  }
  if (!day && tod < last_tod_ - kHalfDayNs) ++continuous_day_;
  if (day) {
    fix.utc_unix_ns = *day * kDayNs + tod;
    last_day_ = day;
  }
  last_tod_ = tod;

  // Quality.
  GnssQuality quality = GnssQuality::kInvalid;
  if (e.gga) {
    quality = quality_of_gga(e.gga->quality);
  } else if (e.gns) {
    for (char m : e.gns->mode) {
      if (m == 0) break;
      const GnssQuality q = quality_of_mode(m);
      if (rank(q) > rank(quality)) quality = q;
    }
  } else if (e.rmc) {
    quality = e.rmc->mode ? quality_of_mode(e.rmc->mode)
                          : (e.rmc->valid ? GnssQuality::kGps : GnssQuality::kInvalid);
    if (!e.rmc->valid) quality = GnssQuality::kInvalid;
  }
  fix.quality = quality;

  // Position: GGA, else GNS, else a valid RMC.
  std::optional<double> lat, lon, alt, sep;
  std::optional<int> sats;
  std::optional<double> hdop = e.hdop;
  if (e.gga && e.gga->latitude_deg && e.gga->longitude_deg) {
    lat = e.gga->latitude_deg, lon = e.gga->longitude_deg;
    alt = e.gga->altitude_msl_m, sep = e.gga->geoid_separation_m;
  } else if (e.gns && e.gns->latitude_deg && e.gns->longitude_deg) {
    lat = e.gns->latitude_deg, lon = e.gns->longitude_deg;
    alt = e.gns->altitude_msl_m, sep = e.gns->geoid_separation_m;
  } else if (e.rmc && e.rmc->valid && e.rmc->latitude_deg && e.rmc->longitude_deg) {
    lat = e.rmc->latitude_deg, lon = e.rmc->longitude_deg;
  }
  if (e.gga) {
    sats = e.gga->satellites_used;
    if (!hdop) hdop = e.gga->hdop;
    fix.dgps_age_s = e.gga->dgps_age_s;
    fix.dgps_station = e.gga->dgps_station;
  } else if (e.gns) {
    sats = e.gns->satellites_used;
    if (!hdop) hdop = e.gns->hdop;
    fix.dgps_age_s = e.gns->dgps_age_s;
    fix.dgps_station = e.gns->dgps_station;
  }
  if (!sats && !e.used.empty()) sats = static_cast<int>(e.used.size());

  // Mode.
  GnssFixMode mode = GnssFixMode::kNoFix;
  const bool no_fix_quality = quality == GnssQuality::kInvalid || quality == GnssQuality::kManual ||
                              quality == GnssQuality::kSimulation;
  // The last 3D epoch's own altitude, when at most kHoldAltitudeNs old.
  const bool held_fresh =
      held_alt_ && ((tod - held_tod_ + kDayNs) % kDayNs) > 0 &&
      ((tod - held_tod_ + kDayNs) % kDayNs) <= kHoldAltitudeNs;
  if (lat && (!no_fix_quality || quality == GnssQuality::kSimulation)) {
    if (e.gsa_fix_type > 0)
      mode = static_cast<GnssFixMode>(e.gsa_fix_type);
    else
      mode = alt || held_fresh ? GnssFixMode::k3D : GnssFixMode::k2D;
    if (mode == GnssFixMode::k3D && !alt) {
      if (held_fresh) {
        alt = held_alt_, sep = held_sep_;
        fix.altitude_held = true;
      } else {
        mode = GnssFixMode::k2D;  // a 3D fix has a height: without any, it is 2D
      }
    }
  }
  fix.mode = mode;
  if (mode == GnssFixMode::k3D && !fix.altitude_held) {
    held_alt_ = alt, held_sep_ = sep, held_tod_ = tod;
  } else if (mode != GnssFixMode::k3D) {
    held_alt_.reset();
  }

  const double nan = std::numeric_limits<double>::quiet_NaN();
  fix.position = Geodetic{nan, nan, nan};
  if (fix.has_position()) {
    fix.position.latitude_deg = *lat;
    fix.position.longitude_deg = *lon;
    fix.altitude_msl_m = alt;
    if (alt && !sep && config_.geoid_model && mode == GnssFixMode::k3D) {
      sep = egm96_separation_m(*lat, *lon);
      fix.geoid_separation_modelled = sep.has_value();
    }
    fix.geoid_separation_m = sep;
    if (alt && sep) {
      fix.position.height_m = *alt + *sep;
      fix.height_known = true;
    }

    // Velocity: RMC, else VTG.
    if (e.rmc && e.rmc->valid && e.rmc->speed_mps) {
      fix.speed_mps = e.rmc->speed_mps;
      fix.track_deg = e.rmc->track_deg;
    } else if (e.vtg && e.vtg->mode != 'N' && e.vtg->speed_mps) {
      fix.speed_mps = e.vtg->speed_mps;
      fix.track_deg = e.vtg->track_true_deg;
    }
    if (e.rmc) fix.magnetic_variation_deg = e.rmc->magnetic_variation_deg;

    // Covariance: GST, else DOPs.
    if (e.gst) {
      if (auto C = covariance_from_gst(*e.gst)) {
        fix.cov_enu = *C;
        fix.cov_source = CovarianceSource::kGst;
      }
    }
    if (!fix.cov_enu) {
      if (auto uere = config_.uere.for_quality(quality)) {
        if (auto C = covariance_from_dops(hdop, e.vdop, e.pdop, *uere,
                                          config_.uere.vertical_to_horizontal)) {
          fix.cov_enu = *C;
          fix.cov_source = CovarianceSource::kDop;
        }
      }
    }
  }
  fix.hdop = hdop;
  fix.vdop = e.vdop;
  fix.pdop = e.pdop;
  fix.satellites_used = sats;
  if (e.hdt) fix.true_heading_deg = e.hdt->heading_deg;

  fix.satellites = std::move(e.sky);
  for (GnssSatellite& sat : fix.satellites) {
    const int sys = system_of(talker_of(sat.talker[0], sat.talker[1]));
    for (const auto& [usys, prn] : e.used)
      if (prn == sat.prn && (usys == 0 || sys == 0 || usys == sys)) sat.used = true;
  }

  // Host time.
  const std::int64_t utc_continuous =
      fix.utc_unix_ns ? *fix.utc_unix_ns : continuous_day_ * kDayNs + tod;
  const ClockModel::Mapping m = clock_.map(utc_continuous, e.first_rx);
  fix.t_ns = m.t_ns;
  fix.time_source = m.source;
  return fix;
}

}  // namespace geoposed::drivers::nmea
