#include "geoposed/simulate/gnss_model.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "geoposed/drivers/nmea/writer.hpp"

namespace geoposed::simulate {
using drivers::nmea::nmea_checksum_ok;
using drivers::nmea::nmea_date;
using drivers::nmea::nmea_latitude;
using drivers::nmea::nmea_longitude;
using drivers::nmea::nmea_sentence;
using drivers::nmea::nmea_time;
using drivers::nmea::utc_fields;
using drivers::nmea::UtcFields;

namespace {
constexpr double kKnot = 1852.0 / 3600.0;  // m/s
double deg2rad(double d) { return d * std::numbers::pi / 180.0; }
}  // namespace

void GnssConfig::set_receiver_defaults() {
  if (receiver == "consumer") {
    main = {0.6, 1.0, 1.5, 2.5, 60.0, 1.0, 0.08};
  } else if (receiver == "sbas") {
    main = {0.35, 0.6, 0.5, 0.8, 120.0, 1.0, 0.05};
  } else if (receiver == "rtk") {
    main = {0.008, 0.015, 0.005, 0.01, 30.0, 0.003, 0.02};
    rtk_float = {0.1, 0.2, 0.25, 0.4, 60.0, 0.05, 0.03};
  } else {
    throw std::invalid_argument("gnss0.receiver: unknown receiver '" + receiver +
                                "' (consumer, sbas or rtk)");
  }
}

GnssModel::GnssModel(const GnssConfig& config, const Scene& scene, const EnuFrame& enu,
                     double declination_deg, std::uint64_t seed)
    : cfg_(config),
      scene_(scene),
      enu_(enu),
      declination_deg_(declination_deg),
      rng_(seed, "gnss0.error"),
      corrupt_rng_(seed, "gnss0.corrupt"),
      outlier_rng_(seed, "gnss0.outlier") {
  Rng sky(seed, "gnss0.sky");
  for (int system = 0; system < 2; ++system)
    for (int i = 0; i < cfg_.satellites_per_constellation; ++i) {
      Satellite s;
      s.system = system;
      s.prn = system == 0 ? 1 + (i * 7 + 3) % 32 : 1 + (i * 5 + 2) % 36;
      s.az0 = sky.uniform(0, 2 * std::numbers::pi);
      s.az_rate = sky.uniform(-1.0, 1.0) * 2 * std::numbers::pi / 43200.0;  // half a turn in 6 h at most
      s.el_mid = deg2rad(sky.uniform(-25.0, 80.0));
      s.el_amp = deg2rad(sky.uniform(2.0, 15.0));
      s.el_period = sky.uniform(3600.0, 20000.0);
      s.el_phase = sky.uniform(0, 2 * std::numbers::pi);
      s.nlos_phase = sky.uniform(0, 1);
      s.reflection_m = sky.uniform(2.0, 15.0);
      sats_.push_back(s);
    }
  misestimate_ = rng_.normal();
}

void GnssModel::corrupt(std::string& line) {
  const int kind = corrupt_rng_.uniform_int(0, 2);
  const std::size_t star = line.rfind('*');
  const std::size_t body_end = star == std::string::npos ? line.size() : star;
  if (kind == 0 && body_end > 2) {  // one flipped character in the body
    const std::size_t i = 1 + corrupt_rng_.bits() % (body_end - 1);
    char c;
    do c = static_cast<char>(corrupt_rng_.uniform_int('0', 'Z'));
    while (c == line[i] || c == '*' || c == '$');
    line[i] = c;
  } else if (kind == 1) {  // truncated (serial buffer overrun)
    line.resize(1 + corrupt_rng_.bits() % std::max<std::size_t>(1, line.size() - 4));
  } else {  // a burst of binary noise
    const std::size_t i = corrupt_rng_.bits() % line.size();
    const std::size_t n = 1 + corrupt_rng_.bits() % 8;
    for (std::size_t k = i; k < std::min(line.size(), i + n); ++k) {
      char c;
      do c = static_cast<char>(corrupt_rng_.uniform_int(1, 255));
      while (c == '\n' || c == '\r');
      line[k] = c;
    }
  }
  if (nmea_checksum_ok(line)) line.resize(line.size() - 1);  // never a valid line by chance
}

GnssEpochTruth GnssModel::epoch(double t, std::int64_t utc_ns, TimestampNs epoch_host_ns,
                                const Eigen::Vector3d& p_WA, const Eigen::Vector3d& v_WA,
                                std::vector<NmeaLine>& lines) {
  const bool rtk = cfg_.receiver == "rtk";
  const double dt = first_ ? 0.0 : t - last_t_;
  // Gauss-Markov processes (stationary start).
  auto gm_step = [&](Eigen::Vector3d& b, const GnssErrorParams& p) {
    const Eigen::Vector3d sigma(p.gm_h_m, p.gm_h_m, p.gm_v_m);
    const double phi = first_ ? 0.0 : std::exp(-dt / p.gm_tau_s);
    const double q = std::sqrt(1.0 - phi * phi);
    for (int i = 0; i < 3; ++i) b[i] = phi * b[i] + sigma[i] * q * rng_.normal();
  };
  gm_step(gm_, cfg_.main);
  if (rtk) gm_step(gm_float_, cfg_.rtk_float);
  {
    const double phi = first_ ? 0.0 : std::exp(-dt / 120.0);
    misestimate_ = phi * misestimate_ + std::sqrt(1 - phi * phi) * rng_.normal();
  }
  first_ = false;
  last_t_ = t;

  GnssEpochTruth e;
  e.epoch_host_ns = epoch_host_ns;
  e.utc_ns = utc_ns;
  e.p_WA_true = p_WA;
  e.v_WA_true = v_WA;

  // Sky: which satellites are usable, and their multipath bias.
  std::vector<Eigen::Vector4d> rows;
  std::vector<double> bias;
  std::vector<int> used_prn[2];
  struct InView {
    int prn, elevation_deg, azimuth_deg, snr_db;
  };
  std::vector<InView> in_view[2];
  int nlos = 0;
  for (const Satellite& s : sats_) {
    const double el = s.el_mid + s.el_amp * std::sin(2 * std::numbers::pi * t / s.el_period + s.el_phase);
    if (el < deg2rad(cfg_.elevation_mask_deg)) continue;
    const double az = s.az0 + s.az_rate * t;
    const Eigen::Vector3d los(std::cos(el) * std::sin(az), std::cos(el) * std::cos(az),
                              std::sin(el));
    double b = 0.0;
    const double el_deg = el * 180.0 / std::numbers::pi;
    double az_deg = std::fmod(az * 180.0 / std::numbers::pi, 360.0);
    if (az_deg < 0) az_deg += 360.0;
    int snr = static_cast<int>(std::lround(28.0 + 18.0 * std::sin(el)));
    if (scene_.ray_blocked(p_WA, los, 1000.0)) {
      const double phase = s.nlos_phase + t / 25.0;
      if (phase - std::floor(phase) >= cfg_.nlos_probability) continue;  // lost
      b = s.reflection_m;  // scaled by the mode's multipath_scale below
      ++nlos;
      snr -= 12;  // a reflection is weaker
    }
    in_view[s.system].push_back({s.prn, static_cast<int>(std::lround(el_deg)),
                                 static_cast<int>(std::lround(az_deg)) % 360, snr});
    rows.push_back(Eigen::Vector4d(-los.x(), -los.y(), -los.z(), 1.0));
    bias.push_back(b);
    used_prn[s.system].push_back(s.prn);
  }
  e.satellites = static_cast<int>(rows.size());
  bool outage = false;
  for (const GnssOutage& o : cfg_.outages)
    if (t >= o.t_s && t < o.t_s + o.duration_s) outage = true;
  Eigen::Matrix4d Q = Eigen::Matrix4d::Zero();
  Eigen::MatrixXd G(rows.size(), 4);
  for (std::size_t i = 0; i < rows.size(); ++i) G.row(i) = rows[i].transpose();
  if (rows.size() >= 4) {
    const Eigen::Matrix4d N = G.transpose() * G;
    Eigen::FullPivLU<Eigen::Matrix4d> lu(N);
    if (lu.isInvertible())
      Q = lu.inverse();
    else
      outage = true;
  } else {
    outage = true;
  }

  const UtcFields utc = utc_fields(utc_ns);
  const std::string time = nmea_time(utc), date = nmea_date(utc);
  std::vector<std::string> sentences;
  if (outage) {
    last_outage_end_ = t;
    e.quality = 0;
    e.reported = enu_.to_geodetic(p_WA);
    const NmeaSentenceSet& set = cfg_.sentences;
    if (set.rmc)
      sentences.push_back(nmea_sentence(fmt::format("GNRMC,{},V,,,,,,,{},,,N", time, date)));
    if (set.vtg) sentences.push_back(nmea_sentence("GNVTG,,T,,M,,N,,K,N"));
    if (set.gga)
      sentences.push_back(
          nmea_sentence(fmt::format("GNGGA,{},,,,,0,{:02d},99.99,,,,,,", time, e.satellites)));
    if (set.gsa) sentences.push_back(nmea_sentence("GNGSA,A,1,,,,,,,,,,,,,99.99,99.99,99.99,1"));
  } else {
    e.hdop = std::sqrt(Q(0, 0) + Q(1, 1));
    e.vdop = std::sqrt(Q(2, 2));
    e.pdop = std::sqrt(Q(0, 0) + Q(1, 1) + Q(2, 2));
    bool fixed = true;
    if (rtk)
      fixed =
          t - last_outage_end_ >= cfg_.rtk_float_after_outage_s && nlos < 2 && e.satellites >= 6;
    const GnssErrorParams& p = (rtk && !fixed) ? cfg_.rtk_float : cfg_.main;
    e.quality = rtk ? (fixed ? 4 : 5) : (cfg_.receiver == "sbas" ? 2 : 1);
    const double sh = p.white_h_m * e.hdop / std::sqrt(2.0), sv = p.white_v_m * e.vdop;
    const Eigen::Vector3d white(rng_.normal(sh), rng_.normal(sh), rng_.normal(sv));
    // Multipath through the least-squares solution.
    Eigen::VectorXd db(bias.size());
    for (std::size_t i = 0; i < bias.size(); ++i) db[i] = bias[i] * p.multipath_scale;
    const Eigen::Vector4d dx = Q * G.transpose() * db;
    e.multipath_W = dx.head<3>();
    if (cfg_.outlier_fraction > 0 && outlier_rng_.bernoulli(cfg_.outlier_fraction)) {
      // Own stream: sessions without outliers keep their bytes.
      const double size = outlier_rng_.uniform(cfg_.outlier_min_m, cfg_.outlier_max_m);
      const double dir = outlier_rng_.uniform(0.0, 2.0 * std::numbers::pi);
      e.multipath_W += Eigen::Vector3d(size * std::sin(dir), size * std::cos(dir),
                                       0.5 * size * outlier_rng_.uniform(-1.0, 1.0));
      e.outlier = true;
    }
    e.error_W = white + ((rtk && !fixed) ? gm_float_ : gm_) + e.multipath_W;
    e.velocity_error_W =
        Eigen::Vector3d(rng_.normal(p.velocity_sigma_mps), rng_.normal(p.velocity_sigma_mps),
                        rng_.normal(p.velocity_sigma_mps * 1.5));
    e.reported = enu_.to_geodetic(p_WA + e.error_W);
    const double f = std::exp(cfg_.sigma_misestimate * misestimate_);
    const double rh = std::hypot(sh, p.gm_h_m) * f, rv = std::hypot(sv, p.gm_v_m) * f;
    const Eigen::Vector3d nlos_W = dx.head<3>();  // what the receiver's RAIM sees of it
    e.sigma_lat_m = std::hypot(rh, 0.5 * nlos_W.y());
    e.sigma_lon_m = std::hypot(rh, 0.5 * nlos_W.x());
    e.sigma_alt_m = std::hypot(rv, 0.5 * nlos_W.z());

    const int pos_dec = rtk ? 7 : 5;
    const int alt_dec = rtk ? 3 : 1;
    const double alt_msl = e.reported.height_m - cfg_.geoid_separation_m;
    const std::string lat = nmea_latitude(e.reported.latitude_deg, pos_dec);
    const std::string lon = nmea_longitude(e.reported.longitude_deg, pos_dec);
    const Eigen::Vector3d v = v_WA + e.velocity_error_W;
    const double speed = v.head<2>().norm();
    if (speed > 0.1) {
      last_course_deg_ = std::atan2(v.x(), v.y()) * 180.0 / std::numbers::pi;
      if (last_course_deg_ < 0) last_course_deg_ += 360.0;
    }
    double mag_course = last_course_deg_ - declination_deg_;
    if (mag_course < 0) mag_course += 360.0;
    if (mag_course >= 360.0) mag_course -= 360.0;
    const char* mode = rtk ? (fixed ? "R" : "F") : (cfg_.receiver == "sbas" ? "D" : "A");
    const double var = std::abs(declination_deg_);
    const NmeaSentenceSet& set = cfg_.sentences;
    if (set.rmc)
      sentences.push_back(nmea_sentence(fmt::format(
          "GNRMC,{},A,{},{},{:.3f},{:.2f},{},{:.1f},{},{}", time, lat, lon, speed / kKnot,
          last_course_deg_, date, var, declination_deg_ >= 0 ? 'E' : 'W', mode)));
    if (set.vtg)
      sentences.push_back(nmea_sentence(fmt::format("GNVTG,{:.2f},T,{:.2f},M,{:.3f},N,{:.3f},K,{}",
                                                    last_course_deg_, mag_course, speed / kKnot,
                                                    speed * 3.6, mode)));
    const std::string age = rtk ? "1.0,0000" : (cfg_.receiver == "sbas" ? "2.0,0131" : ",");
    if (set.gga)
      sentences.push_back(nmea_sentence(fmt::format(
          "GNGGA,{},{},{},{},{:02d},{:.2f},{:.{}f},M,{:.1f},M,{}", time, lat, lon, e.quality,
          e.satellites, e.hdop, alt_msl, alt_dec, cfg_.geoid_separation_m, age)));
    for (int system = 0; system < 2 && set.gsa; ++system) {
      std::string prns;
      for (int k = 0; k < 12; ++k)
        prns += k < static_cast<int>(used_prn[system].size())
                    ? fmt::format("{:02d},", used_prn[system][k])
                    : std::string(",");
      sentences.push_back(nmea_sentence(fmt::format("GNGSA,A,3,{}{:.2f},{:.2f},{:.2f},{}", prns,
                                                    e.pdop, e.hdop, e.vdop, system == 0 ? 1 : 3)));
    }
    if (set.gsv)
      for (int system = 0; system < 2; ++system) {
        const std::vector<InView>& v = in_view[system];
        const int total = std::max<int>(1, (static_cast<int>(v.size()) + 3) / 4);
        for (int k = 0; k < total; ++k) {
          std::string body =
              fmt::format("{}GSV,{},{},{:02d}", system == 0 ? "GP" : "GA", total, k + 1, v.size());
          for (std::size_t i = 4 * k; i < std::min(v.size(), std::size_t(4 * k + 4)); ++i)
            body += fmt::format(",{:02d},{:02d},{:03d},{:02d}", v[i].prn, v[i].elevation_deg,
                                v[i].azimuth_deg, std::clamp(v[i].snr_db, 0, 99));
          sentences.push_back(nmea_sentence(body));
        }
      }
    if (set.gst) {
      const double smaj = std::max(e.sigma_lat_m, e.sigma_lon_m) * 1.05;
      const double smin = std::min(e.sigma_lat_m, e.sigma_lon_m) * 0.95;
      const double orient = e.sigma_lat_m >= e.sigma_lon_m ? 0.0 : 90.0;
      const double rms = std::hypot(p.white_h_m, p.gm_h_m) * f;
      sentences.push_back(nmea_sentence(
          fmt::format("GNGST,{},{:.3f},{:.3f},{:.3f},{:.1f},{:.3f},{:.3f},{:.3f}", time, rms, smaj,
                      smin, orient, e.sigma_lat_m, e.sigma_lon_m, e.sigma_alt_m)));
    }
  }
  // Receive times: latency to the first byte, then the bytes of each sentence.
  // One serial line: an epoch's first byte waits for the previous epoch's last byte.
  const double latency_s = 1e-3 * rng_.uniform(cfg_.latency_min_ms, cfg_.latency_max_ms);
  const TimestampNs start_ns = std::max(
      epoch_host_ns + static_cast<TimestampNs>(std::llround(latency_s * 1e9)), last_rx_ns_);
  double bytes = 0;
  for (std::string& s : sentences) {
    bytes += static_cast<double>(s.size() + 2);
    NmeaLine line;
    line.rx_ns = start_ns + static_cast<TimestampNs>(std::llround(bytes * 10.0 / cfg_.baud * 1e9));
    last_rx_ns_ = line.rx_ns;
    if (corrupt_rng_.bernoulli(cfg_.corrupt_fraction)) {
      corrupt(s);
      line.corrupt = true;
    }
    line.text = s;
    lines.push_back(std::move(line));
  }
  return e;
}

}  // namespace geoposed::simulate
