#pragma once
// GNSS receiver model: antenna truth -> position error -> NMEA sentences with receive times.
//
// The error of a fix is the sum of
//  - white noise, scaled by the DOPs of the satellites in use,
//  - a first-order Gauss-Markov bias (metres for consumer receivers, centimetres for RTK
//    fixed), b_k+1 = exp(-dt/tau) b_k + sigma sqrt(1 - exp(-2 dt/tau)) n,
//  - multipath: satellites hidden by a facade but tracked through a reflection (NLOS)
//    get a pseudorange bias of the reflection's extra path; it maps into position through
//    the least-squares solution (G^T G)^-1 G^T, so it grows near tall facades.
// Satellites move slowly on the sky (two constellations, GPS and Galileo); each epoch the
// scene decides which are visible (line of sight not blocked by a facade, above the mask).
// Fewer than 4 usable satellites, or a scheduled outage, give no fix (quality 0, RMC V).
// DOPs come from the geometry in use; GST sigmas follow the model's sigmas with a slowly
// varying misestimation factor, so they track the real error without equalling it.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "geoposed/core/geodesy.hpp"
#include "geoposed/core/time.hpp"
#include "geoposed/simulate/rng.hpp"
#include "geoposed/simulate/scene.hpp"

namespace geoposed::simulate {

/// Error parameters of one receiver mode (one-sigma, metres per axis).
struct GnssErrorParams {
  double white_h_m = 0.6, white_v_m = 1.0;  ///< white noise at HDOP = 1 / VDOP = 1
  double gm_h_m = 1.5, gm_v_m = 2.5, gm_tau_s = 60.0;
  double multipath_scale = 1.0;  ///< scales the NLOS pseudorange biases
  double velocity_sigma_mps = 0.08;
};

struct GnssOutage {
  double t_s = 0.0, duration_s = 0.0;
};

/// Which sentences the receiver sends each epoch (GN talker; GSV per constellation with
/// GP/GA talkers). The default is the simulator's original set (no GSV); receivers differ:
/// u-blox M8 sends RMC, VTG, GGA, GSA, GSV, GLL by default and GST only when configured.
struct NmeaSentenceSet {
  bool rmc = true, vtg = true, gga = true, gsa = true, gsv = false, gst = true;
};

/// Scenario key `gnss0`.
struct GnssConfig {
  bool enabled = true;
  std::string receiver = "consumer";  ///< consumer | sbas | rtk
  double rate_hz = 1.0;
  Eigen::Vector3d p_imu_antenna = Eigen::Vector3d(0.0, 0.0, 0.05);
  double latency_min_ms = 50.0, latency_max_ms = 150.0;  ///< epoch -> first byte
  double baud = 115200.0;                                ///< staggers the sentences of an epoch
  double corrupt_fraction = 0.003;                       ///< fraction of lines corrupted
  std::vector<GnssOutage> outages;
  double elevation_mask_deg = 10.0;
  double nlos_probability = 0.25;  ///< chance that a hidden satellite is tracked via a reflection
  double sigma_misestimate = 0.3;  ///< log-spread of reported vs. true sigma
  double rtk_float_after_outage_s = 20.0;
  double geoid_separation_m = 47.6;  ///< printed in GGA (0.1 m resolution)
  int satellites_per_constellation = 14;
  NmeaSentenceSet sentences;
  /// Multipath outliers beyond the NLOS model: each fix, with this probability, gets an
  /// extra error of outlier_min_m..outlier_max_m in a random horizontal direction (plus
  /// up to half of it vertically) that GST does not report. 0 by default (device profiles).
  double outlier_fraction = 0.0;
  double outlier_min_m = 3.0, outlier_max_m = 15.0;
  /// Per-mode parameters; defaults follow `receiver` (set_receiver_defaults()).
  GnssErrorParams main;  ///< consumer / SBAS / RTK fixed
  GnssErrorParams rtk_float;
  void set_receiver_defaults();  ///< throws std::invalid_argument for unknown receivers
};

/// Truth and injected error of one epoch (in-process API for tests and tools).
struct GnssEpochTruth {
  TimestampNs epoch_host_ns = 0;  ///< the epoch on the host clock
  std::int64_t utc_ns = 0;        ///< the epoch in UTC (ns since 1970)
  int quality = 0;                ///< GGA fix quality (0 = none)
  int satellites = 0;
  double hdop = 0, vdop = 0, pdop = 0;
  Eigen::Vector3d p_WA_true = Eigen::Vector3d::Zero();  ///< antenna, W
  Eigen::Vector3d v_WA_true = Eigen::Vector3d::Zero();
  Eigen::Vector3d error_W = Eigen::Vector3d::Zero();      ///< injected position error (ENU)
  Eigen::Vector3d multipath_W = Eigen::Vector3d::Zero();  ///< its multipath part (with outliers)
  bool outlier = false;  ///< this fix carries a multipath outlier (outlier_fraction)
  Eigen::Vector3d velocity_error_W = Eigen::Vector3d::Zero();
  Geodetic reported;  ///< position put into the sentences (before rounding)
  double sigma_lat_m = 0, sigma_lon_m = 0, sigma_alt_m = 0;  ///< as reported in GST
};

/// One line of gnss0/nmea.txt.
struct NmeaLine {
  TimestampNs rx_ns = 0;
  std::string text;
  bool corrupt = false;  ///< deliberately corrupted (bad checksum, truncated, noise)
};

/// The receiver. Call epoch() in time order.
class GnssModel {
 public:
  GnssModel(const GnssConfig& config, const Scene& scene, const EnuFrame& enu,
            double declination_deg, std::uint64_t seed);
  /// One epoch at scenario time t_s (UTC utc_ns, host epoch_host_ns) for the true antenna
  /// position and velocity; appends its sentences to `lines`.
  GnssEpochTruth epoch(double t_s, std::int64_t utc_ns, TimestampNs epoch_host_ns,
                       const Eigen::Vector3d& p_WA, const Eigen::Vector3d& v_WA,
                       std::vector<NmeaLine>& lines);

 private:
  struct Satellite {
    int system = 0, prn = 0;  // system 0 GPS (NMEA id 1), 1 Galileo (NMEA id 3)
    double az0 = 0, az_rate = 0, el_mid = 0, el_amp = 0, el_period = 0, el_phase = 0;
    double nlos_phase = 0, reflection_m = 0;
  };
  void corrupt(std::string& line);

  GnssConfig cfg_;
  const Scene& scene_;
  const EnuFrame& enu_;
  double declination_deg_;
  Rng rng_, corrupt_rng_, outlier_rng_;
  std::vector<Satellite> sats_;
  Eigen::Vector3d gm_ = Eigen::Vector3d::Zero(), gm_float_ = Eigen::Vector3d::Zero();
  double misestimate_ = 0.0;
  double last_t_ = 0.0;
  bool first_ = true;
  double last_outage_end_ = 0.0;  // RTK starts float (convergence)
  double last_course_deg_ = 0.0;
  TimestampNs last_rx_ns_ = 0;  // last byte of the previous epoch
};

}  // namespace geoposed::simulate
