#pragma once
// Sensor calibration, as session.yaml (Kalibr names) or EuRoC sensor.yaml give it.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace geoposed {

enum class DistortionModel { kNone, kRadTan, kEquidistant };

/// "none", "radtan", "equidistant" (and EuRoC's "radial-tangential").
std::optional<DistortionModel> parse_distortion_model(const std::string& name);
std::string to_string(DistortionModel model);

/// The largest image side a calibration may name [px].
inline constexpr int kMaxImageSide = 65535;

/// An image resolution read from a file as two numbers (`resolution: [w, h]`): both
/// whole and in 1..kMaxImageSide, or nullopt. (Checked before any conversion to int:
/// casting 4.8e123 to int is undefined behaviour.)
std::optional<std::pair<int, int>> image_size(double width, double height);

/// Pinhole camera with optional distortion; extrinsics relative to the IMU (body) frame.
/// Invariant: distortion_coeffs has 4 entries for radtan (k1 k2 p1 p2) and equidistant
/// (k1..k4), 0 for none.
struct CameraCalibration {
  std::string camera_model = "pinhole";
  double fu = 0, fv = 0, pu = 0, pv = 0;  ///< focal lengths and principal point [px]
  DistortionModel distortion_model = DistortionModel::kNone;
  std::vector<double> distortion_coeffs;
  int width = 0, height = 0;  ///< resolution [px]
  /// Maps IMU-frame points into the camera frame: p_C = T_cam_imu * p_B (i.e. T_C_B).
  Eigen::Isometry3d T_cam_imu = Eigen::Isometry3d::Identity();
  double timeshift_cam_imu_s = 0.0;  ///< t_imu = t_cam + timeshift_cam_imu
  double rate_hz = 0.0;              ///< nominal frame rate
};

/// IMU noise model, continuous-time densities in Kalibr's names and units.
struct ImuNoiseModel {
  double update_rate_hz = 0.0;
  double gyroscope_noise_density = 0.0;      ///< rad / s / sqrt(Hz)
  double gyroscope_random_walk = 0.0;        ///< rad / s^2 / sqrt(Hz)
  double accelerometer_noise_density = 0.0;  ///< m / s^2 / sqrt(Hz)
  double accelerometer_random_walk = 0.0;    ///< m / s^3 / sqrt(Hz)
  /// The spread of the sensor's bias when the filter starts (its turn-on bias left after
  /// whatever calibration the device applies), per axis, 1 sigma (keys
  /// `imu0.gyroscope_bias_sigma` [rad/s] and `imu0.accelerometer_bias_sigma` [m/s^2],
  /// which Kalibr and other readers ignore as unknown keys). Absent: unknown, and the
  /// filter takes the spread of the device population it is meant for (docs/fusion.md).
  std::optional<double> gyroscope_bias_sigma;
  std::optional<double> accelerometer_bias_sigma;

  /// What a declared bias sigma may be, in every reader: > 0, and below what no working
  /// IMU has (1 rad/s, 10 m/s^2).
  static constexpr double kGyroBiasSigmaMin = 1e-7, kGyroBiasSigmaMax = 1.0;
  static constexpr double kAccelBiasSigmaMin = 1e-6, kAccelBiasSigmaMax = 10.0;
};

struct GnssCalibration {
  Eigen::Vector3d p_imu_antenna = Eigen::Vector3d::Zero();  ///< antenna phase centre in B [m]
};

struct MagCalibration {
  std::optional<double> declination_deg;  ///< true north = magnetic north + declination
  /// The samples are hard-iron calibrated to within this sigma per axis [uT] (key
  /// `mag0.hard_iron_sigma_uT`, which other readers ignore as an unknown key): the
  /// filter's online calibration starts converged from it. Absent: raw, or unknown.
  std::optional<double> hard_iron_sigma_uT;
};

/// Everything a session knows about its sensors. A block is present when the session
/// gives it; a stream that is present always has its block (the reader enforces this).
struct SessionCalibration {
  std::optional<CameraCalibration> cam0;
  std::optional<ImuNoiseModel> imu0;
  std::optional<GnssCalibration> gnss0;
  std::optional<MagCalibration> mag0;
};

}  // namespace geoposed
