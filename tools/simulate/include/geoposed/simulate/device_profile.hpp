#pragma once
// Device profiles: a population of devices for the simulator. A profile is data, a table
// of ranges of every sensor defect real devices show (docs/simulator.md gives each range
// and where it comes from); draw_device() draws one device from it, deterministically
// from the seed with the simulator's Rng (stream "device.<profile>"), and apply_device()
// puts that device into a scenario before it is simulated.
//
// The drawn defects are the session's ground truth (written next to the ground-truth
// file by the Simulator): what a filter may read is only what a real device tells it,
// i.e. the datasheet noise figures of the drawn IMU part in session.yaml.

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "geoposed/simulate/gnss_model.hpp"
#include "geoposed/simulate/mag_model.hpp"

namespace geoposed::simulate {

struct Scenario;

/// A closed interval [lo, hi] a value is drawn from uniformly. Invariant: lo <= hi.
struct Range {
  double lo = 0.0, hi = 0.0;
  bool contains(double x) const { return x >= lo && x <= hi; }
};

/// An IMU part: its datasheet's typical noise densities (continuous time, Kalibr units).
struct ImuPart {
  std::string name;
  double gyroscope_noise_density = 0;      ///< rad / s / sqrt(Hz)
  double accelerometer_noise_density = 0;  ///< m / s^2 / sqrt(Hz)
};

/// A receiver's NMEA output: which sentences it sends each epoch.
struct SentenceSetSpec {
  std::string name;  ///< "gga", "rmc-gga", "full"
  NmeaSentenceSet sentences;
};

/// One profile: the ranges of every defect. Per-axis ranges are of the magnitude, the
/// sign is drawn separately (each with probability 1/2).
struct DeviceProfile {
  std::string name, description;
  // Magnetometer.
  Range hard_iron_uT;  ///< per axis
  /// What its sessions declare (session.yaml mag0.hard_iron_sigma_uT): a calibrated
  /// sensor's bound; none for a raw one.
  std::optional<double> declared_hard_iron_sigma_uT;
  Range soft_iron;     ///< level s: diagonal 1 + U(-s, s), off-diagonal U(-s/2, s/2), symmetric
  Range mag_noise_uT;  ///< white noise per axis
  Range mag_transients_per_min;  ///< passing vehicles, tram lines, bridges (0: none)
  Range mag_transient_uT;        ///< peak field of one transient
  Range mag_transient_s;         ///< its duration
  // IMU.
  std::vector<ImuPart> imu_parts;        ///< one is drawn; its figures go to session.yaml
  Range imu_noise_factor;                ///< true noise = datasheet figure x factor
  Range accel_bias_mps2, gyro_bias_rps;  ///< initial bias per axis
  // GNSS receiver.
  Range latency_ms;              ///< mean epoch -> first byte; each epoch within +-10 ms of it
  Range vertical_ratio;          ///< vertical sigma / horizontal sigma (white and Gauss-Markov)
  Range gm_tau_s;                ///< Gauss-Markov correlation time
  double gst_probability = 0.5;  ///< chance that the receiver sends GST (not with "gga")
  Range multipath_fraction;      ///< fraction of fixes with a multipath outlier
  Range multipath_outlier_m;     ///< size of an outlier (horizontal; half of it vertical)
  std::vector<SentenceSetSpec> sentence_sets;  ///< one is drawn
  // Camera mounting relative to the platform (the device as held or mounted).
  Range camera_yaw_deg, camera_pitch_deg, camera_roll_deg;
  std::vector<double>
      camera_roll_steps_deg;  ///< added to the roll (portrait/landscape); may be empty
};

/// One drawn device: the value of every defect. Everything here is ground truth.
struct DeviceDraw {
  std::string profile;
  std::uint64_t seed = 0;
  Eigen::Vector3d hard_iron_uT = Eigen::Vector3d::Zero();
  std::optional<double> declared_hard_iron_sigma_uT;  ///< the profile's declaration
  Eigen::Matrix3d soft_iron = Eigen::Matrix3d::Identity();
  double soft_iron_level = 0;  ///< the drawn s
  double mag_noise_uT = 0;
  std::vector<MagTransient> mag_transients;
  std::string imu_part;
  double gyroscope_noise_density = 0, accelerometer_noise_density = 0;  ///< datasheet figures
  double imu_noise_factor = 1;
  Eigen::Vector3d accel_bias_mps2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_bias_rps = Eigen::Vector3d::Zero();
  double latency_ms = 0;
  double vertical_ratio = 1;
  double gm_tau_s = 60;
  std::string sentence_set;
  NmeaSentenceSet sentences;
  double multipath_fraction = 0;
  Range multipath_outlier_m;
  double camera_yaw_deg = 0, camera_pitch_deg = 0, camera_roll_deg = 0;
};

/// The built-in profiles: raw-iio, phone, car, and random (the envelope of all three).
const std::vector<DeviceProfile>& device_profiles();
/// A profile by name; throws std::invalid_argument naming the known ones.
const DeviceProfile& find_device_profile(const std::string& name);

/// Draws one device from `profile` for `seed`; transients are spread over [0, duration_s].
DeviceDraw draw_device(const DeviceProfile& profile, std::uint64_t seed, double duration_s);

/// Puts the drawn device into the scenario: magnetometer hard/soft iron, noise and
/// transients; IMU part noise (session.yaml gets the datasheet figures, the sensor the
/// factor times them) and initial biases; the receiver's latency, vertical ratio, tau,
/// sentences and multipath outliers (on the scenario's receiver defaults); the camera
/// mounting (composed with the scenario's).
void apply_device(const DeviceDraw& device, Scenario& scenario);

/// The drawn device as JSON text (the session's state_groundtruth_estimate0/device.json).
std::string device_json(const DeviceDraw& device);

}  // namespace geoposed::simulate
