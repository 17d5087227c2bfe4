#include "geoposed/service/gpsd_reports.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>

#include "geoposed/drivers/nmea/geoid.hpp"
#include "geoposed/drivers/nmea/writer.hpp"
#include "geoposed/proto/geopose.hpp"

namespace geoposed::service {
namespace {

using nlohmann::ordered_json;

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

struct Local {
  Geodetic position;
  Eigen::Matrix3d R_L_W;
};

Local local_frame(const FusedState& s) {
  const EnuFrame W(s.origin);
  Local l;
  l.position = W.to_geodetic(s.pose.p_WX);
  l.R_L_W = EnuFrame(s.origin).R_W_L(l.position).transpose();
  return l;
}

/// The geoid separation at the fused position: the receiver's (sent or modelled) when
/// there is a fix, else EGM96's.
std::optional<double> geoid_sep(const FusedState& s, const Geodetic& at) {
  if (s.fix && s.fix->geoid_separation_m) return s.fix->geoid_separation_m;
  return drivers::nmea::egm96_separation_m(at.latitude_deg, at.longitude_deg);
}

std::optional<double> msl(const FusedState& s, const Geodetic& at) {
  if (const auto n = geoid_sep(s, at)) return at.height_m - *n;
  return std::nullopt;
}

int mode_of(const FusedState& s) {
  if (s.pose.initialised) return 3;
  if (s.fix) return std::max(1, static_cast<int>(s.fix->mode));
  return 1;
}

double round_to(double v, double unit) {
  const double inv = std::round(1.0 / unit);
  return std::round(v * inv) / inv;
}

void put_time(ordered_json& j, const FusedState& s) {
  if (s.utc_unix_ns) j["time"] = iso8601(*s.utc_unix_ns);
}

// Positions with 7 decimals of minutes (~0.2 mm): the fused pose is finer than a fix.
std::string nmea_lat(double deg) { return drivers::nmea::nmea_latitude(deg, 7); }
std::string nmea_lon(double deg) { return drivers::nmea::nmea_longitude(deg, 7); }

std::string sentence(const std::string& body) { return drivers::nmea::nmea_sentence(body) + "\r\n"; }

}  // namespace

std::string iso8601(std::int64_t utc_unix_ns) { return drivers::nmea::iso8601_utc(utc_unix_ns); }

Eigen::Matrix3d device_in_body(const FusedState& s) {
  if (!s.q_BC) return Eigen::Matrix3d::Identity();
  Eigen::Matrix3d R_C_D;
  R_C_D.col(0) = Eigen::Vector3d::UnitZ();    // x_D: the optical axis
  R_C_D.col(1) = -Eigen::Vector3d::UnitX();   // y_D: the image's left
  R_C_D.col(2) = -Eigen::Vector3d::UnitY();   // z_D: the image's top
  return s.q_BC->normalized().toRotationMatrix() * R_C_D;
}

std::string version_json(const std::string& software_version) {
  ordered_json j;
  j["class"] = "VERSION";
  j["release"] = "3.22";
  j["rev"] = "geoposed " + software_version;
  j["proto_major"] = 3;
  j["proto_minor"] = 14;
  return j.dump();
}

std::string devices_json() {
  ordered_json dev;
  dev["class"] = "DEVICE";
  dev["path"] = kGpsdDevice;
  dev["driver"] = "geoposed";
  dev["flags"] = 1;  // SEEN_GPS
  ordered_json j;
  j["class"] = "DEVICES";
  j["devices"] = ordered_json::array({dev});
  return j.dump();
}

drivers::nmea::TpvReport tpv_report(const FusedState& s) {
  const Local l = local_frame(s);
  drivers::nmea::TpvReport r;
  r.device = kGpsdDevice;
  r.mode = mode_of(s);
  if (s.fix && s.fix->has_position()) r.status = drivers::nmea::tpv_status(s.fix->quality);
  r.utc_unix_ns = s.utc_unix_ns;
  r.lat_deg = l.position.latitude_deg;
  r.lon_deg = l.position.longitude_deg;
  r.alt_hae_m = l.position.height_m;
  r.geoid_sep_m = geoid_sep(s, l.position);
  if (r.geoid_sep_m) r.alt_msl_m = l.position.height_m - *r.geoid_sep_m;
  if (s.pose.covariance) {
    const Eigen::Matrix3d P_L =
        l.R_L_W * s.pose.covariance->topLeftCorner<3, 3>() * l.R_L_W.transpose();
    drivers::nmea::set_tpv_errors(P_L, r.mode == 3, r);
  }
  if (s.pose.v_WX) {
    const Eigen::Vector3d v_L = l.R_L_W * *s.pose.v_WX;
    double track = std::atan2(v_L.x(), v_L.y()) * kRadToDeg;
    if (track < 0) track += 360.0;
    r.track_deg = track;
    r.speed_mps = std::hypot(v_L.x(), v_L.y());
    r.climb_mps = v_L.z();
  }
  return r;
}

std::string tpv_json(const FusedState& s) { return drivers::nmea::tpv_json(tpv_report(s)); }

std::string att_json(const FusedState& s) {
  const Local l = local_frame(s);
  const Eigen::Matrix3d R_L_D =
      l.R_L_W * s.pose.q_WX.normalized().toRotationMatrix() * device_in_body(s);
  const Eigen::Vector3d x = R_L_D.col(0), y = R_L_D.col(1), z = R_L_D.col(2);
  double heading = std::atan2(x.x(), x.y()) * kRadToDeg;
  if (heading < 0) heading += 360.0;
  const double pitch = std::asin(std::clamp(x.z(), -1.0, 1.0)) * kRadToDeg;
  const double roll = std::atan2(y.z(), z.z()) * kRadToDeg;
  ordered_json j;
  j["class"] = "ATT";
  j["device"] = kGpsdDevice;
  put_time(j, s);
  heading = round_to(heading, 1e-4);
  if (heading >= 360.0) heading -= 360.0;  // -1e-17 degrees is north: 0, not 360
  j["heading"] = heading;
  j["pitch"] = round_to(pitch, 1e-4);
  j["roll"] = round_to(roll, 1e-4);
  return j.dump();
}

std::string sky_json(const GnssFix& f) {
  ordered_json j;
  j["class"] = "SKY";
  j["device"] = kGpsdDevice;
  if (f.utc_unix_ns) j["time"] = iso8601(*f.utc_unix_ns);
  // gpsd's order; NMEA carries no xdop, ydop, tdop or gdop.
  if (f.vdop) j["vdop"] = *f.vdop;
  if (f.hdop) j["hdop"] = *f.hdop;
  if (f.pdop) j["pdop"] = *f.pdop;
  if (!f.satellites.empty()) j["nSat"] = f.satellites.size();
  if (f.satellites_used) j["uSat"] = *f.satellites_used;
  if (!f.satellites.empty()) {
    ordered_json sats = ordered_json::array();
    for (const GnssSatellite& sat : f.satellites) {
      ordered_json o;
      o["PRN"] = sat.prn;
      if (sat.elevation_deg) o["el"] = *sat.elevation_deg;
      if (sat.azimuth_deg) o["az"] = *sat.azimuth_deg;
      if (sat.snr_dbhz) o["ss"] = *sat.snr_dbhz;
      o["used"] = sat.used;
      sats.push_back(std::move(o));
    }
    j["satellites"] = std::move(sats);
  }
  return j.dump();
}

std::string geopose_json(const FusedState& s) {
  const EnuFrame W(s.origin);
  const Geodetic at = W.to_geodetic(s.pose.p_WX);
  const auto g = proto::to_geopose(s.origin, at, s.pose.q_WX);
  ordered_json j;
  j["class"] = "GEOPOSE";
  j["device"] = kGpsdDevice;
  put_time(j, s);
  j["t_ns"] = s.pose.t_ns;
  j["position"] = {{"lat", at.latitude_deg}, {"lon", at.longitude_deg}, {"h", at.height_m}};
  j["quaternion"] = {
      {"x", g.q_L_X.x()}, {"y", g.q_L_X.y()}, {"z", g.q_L_X.z()}, {"w", g.q_L_X.w()}};
  return j.dump();
}

std::vector<std::string> nmea_sentences(const FusedState& s) {
  const Local l = local_frame(s);
  std::string time, date;
  if (s.utc_unix_ns && *s.utc_unix_ns >= 0) {
    const drivers::nmea::UtcFields utc = drivers::nmea::utc_fields(*s.utc_unix_ns);
    time = drivers::nmea::nmea_time(utc);
    date = drivers::nmea::nmea_date(utc);
  }
  const int quality = s.fix ? static_cast<int>(s.fix->quality) : (s.pose.initialised ? 6 : 0);
  const bool valid = s.pose.initialised || quality > 0;
  auto dop = [&](std::optional<double> GnssFix::*field) {
    return s.fix && (*s.fix).*field ? fmt::format("{:.1f}", *((*s.fix).*field)) : std::string();
  };
  const std::string hdop = dop(&GnssFix::hdop), vdop = dop(&GnssFix::vdop),
                    pdop = dop(&GnssFix::pdop);
  const std::string sats =
      s.fix && s.fix->satellites_used ? fmt::format("{:02}", *s.fix->satellites_used) : "";
  const auto alt_msl = msl(s, l.position);
  const double sep = alt_msl ? l.position.height_m - *alt_msl : 0.0;
  const double alt_gga = alt_msl ? *alt_msl : l.position.height_m;  // no geoid: HAE, sep 0
  std::vector<std::string> out;
  out.push_back(sentence(fmt::format(
      "GPGGA,{},{},{},{},{},{},{:.3f},M,{:.3f},M,,", time, nmea_lat(l.position.latitude_deg),
      nmea_lon(l.position.longitude_deg), quality, sats, hdop, alt_gga, sep)));
  std::string speed, track;
  if (s.pose.v_WX) {
    const Eigen::Vector3d v_L = l.R_L_W * *s.pose.v_WX;
    double tr = std::atan2(v_L.x(), v_L.y()) * kRadToDeg;
    if (tr < 0) tr += 360.0;
    speed = fmt::format("{:.3f}", std::hypot(v_L.x(), v_L.y()) / 0.514444);
    track = fmt::format("{:.2f}", tr);
  }
  const char mode_ind = !valid ? 'N' : (quality == 2 ? 'D' : (quality == 6 ? 'E' : 'A'));
  out.push_back(sentence(fmt::format(
      "GPRMC,{},{},{},{},{},{},{},,,{}", time, valid ? 'A' : 'V', nmea_lat(l.position.latitude_deg),
      nmea_lon(l.position.longitude_deg), speed, track, date, mode_ind)));
  out.push_back(sentence(
      fmt::format("GPGSA,A,{},,,,,,,,,,,,,{},{},{}", valid ? mode_of(s) : 1, pdop, hdop, vdop)));
  if (s.pose.covariance) {
    const Eigen::Matrix3d P_L =
        l.R_L_W * s.pose.covariance->topLeftCorner<3, 3>() * l.R_L_W.transpose();
    const Eigen::Matrix2d H = P_L.topLeftCorner<2, 2>();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(H);
    const double smin = std::sqrt(std::max(0.0, es.eigenvalues()(0)));
    const double smaj = std::sqrt(std::max(0.0, es.eigenvalues()(1)));
    const Eigen::Vector2d major = es.eigenvectors().col(1);
    double orient = std::atan2(major.x(), major.y()) * kRadToDeg;  // from true north
    if (orient < 0) orient += 180.0;
    if (orient >= 180.0) orient -= 180.0;
    const double rms = std::sqrt(std::max(0.0, P_L.trace()));
    out.push_back(sentence(
        fmt::format("GPGST,{},{:.3f},{:.3f},{:.3f},{:.1f},{:.3f},{:.3f},{:.3f}", time, rms, smaj,
                    smin, orient, std::sqrt(std::max(0.0, P_L(1, 1))),
                    std::sqrt(std::max(0.0, P_L(0, 0))), std::sqrt(std::max(0.0, P_L(2, 2))))));
  }
  return out;
}

}  // namespace geoposed::service
