#pragma once
// Magnetometer model: the Earth's field at the origin (constant declination, inclination
// and intensity), local disturbances near some facades, hard- and soft-iron distortion of
// the device, white noise. Axes coincide with the body frame B.
//
// m_B = S * (R_WB^T (m_W + d_W(p_WB))) + h + n, with m_W the Earth's field in ENU,
// d_W the sum of the facades' disturbances, S the soft-iron matrix, h the hard-iron offset.

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "geoposed/core/samples.hpp"
#include "geoposed/simulate/rng.hpp"
#include "geoposed/simulate/scene.hpp"
#include "geoposed/simulate/trajectory.hpp"

namespace geoposed::simulate {

/// A transient disturbance (a passing vehicle, a tram line, a bridge): `field_W` at its
/// peak, a raised-cosine envelope over [t_s, t_s + duration_s].
struct MagTransient {
  double t_s = 0.0, duration_s = 1.0;
  Eigen::Vector3d field_W = Eigen::Vector3d::Zero();
};

/// Scenario key `mag0`. Defaults: Graz, 2025, from the NOAA/BGS World Magnetic Model
/// (WMM2025) calculator: declination about +4.9 deg (east), inclination about 64 deg
/// (down), total intensity about 48.5 uT. (GeographicLib's MagneticModel needs model
/// data that Debian does not ship, so constants are used.)
struct MagConfig {
  bool enabled = true;
  double rate_hz = 50.0;
  double declination_deg = 4.9;   ///< true north = magnetic north + declination
  double inclination_deg = 64.0;  ///< positive: field points below the horizon
  double intensity_uT = 48.5;
  /// Default: the residual of a calibrated magnetometer, as phones and tablets deliver
  /// it (Android's TYPE_MAGNETIC_FIELD is hard-iron compensated by the OS). The session
  /// format has no key for a hard-iron offset, and the filter does not estimate one, so a
  /// raw sensor's offset (street-drive: a car's, tens of uT) defeats the heading update:
  /// see docs/fusion.md.
  Eigen::Vector3d hard_iron_uT = Eigen::Vector3d(0.5, -0.3, 0.4);
  /// What the session declares about its calibration (session.yaml
  /// `mag0.hard_iron_sigma_uT`): the default sensor is a calibrated one and says so (1 uT);
  /// a scenario that sets hard_iron_uT without this key (a raw sensor) declares nothing,
  /// as do the raw-iio and car profiles; phone declares its bound.
  std::optional<double> declared_hard_iron_sigma_uT = 1.0;
  Eigen::Matrix3d soft_iron = Eigen::Matrix3d::Identity();
  double noise_uT = 0.4;
  bool disturbances = true;              ///< use the scene's facade disturbances
  std::vector<MagTransient> transients;  ///< none by default (device profiles add them)
};

/// The Earth's field in ENU [uT] for a declination / inclination / intensity.
Eigen::Vector3d earth_field_W(const MagConfig& config);

class MagModel {
 public:
  MagModel(const MagConfig& config, const Scene& scene, std::uint64_t seed);
  MagSample measure(TimestampNs t_ns, const TrajectoryState& state, double t_s = 0.0);
  /// Disturbance field at a point (sum over facades) [uT, W].
  Eigen::Vector3d disturbance_W(const Eigen::Vector3d& p_W) const;
  /// The transients' field at scenario time t [uT, W].
  Eigen::Vector3d transient_W(double t_s) const;

 private:
  MagConfig cfg_;
  const Scene& scene_;
  Rng rng_;
  Eigen::Vector3d m_W_;
};

}  // namespace geoposed::simulate
