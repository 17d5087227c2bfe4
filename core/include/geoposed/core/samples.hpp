#pragma once
// Sensor samples: what drivers produce, what sessions store, what estimators consume.
//
// Each sample carries its host-clock timestamp (see time.hpp). Vectors are in the
// frame written into their name (B = body/IMU frame, W = world ENU frame), in SI units
// except the magnetic field, which is in microtesla as in the session format.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <variant>

#include "geoposed/core/time.hpp"

namespace geoposed {

/// One gyroscope + accelerometer reading, in the body frame B.
struct ImuSample {
  TimestampNs t_ns = 0;
  Eigen::Vector3d w_B = Eigen::Vector3d::Zero();  ///< angular rate [rad/s]
  Eigen::Vector3d a_B =
      Eigen::Vector3d::Zero();  ///< specific force [m/s^2]; +9.81 z at rest, level
};

/// One magnetometer reading; the magnetometer axes coincide with B.
struct MagSample {
  TimestampNs t_ns = 0;
  Eigen::Vector3d m_B = Eigen::Vector3d::Zero();  ///< magnetic field [uT]
};

/// A camera frame. The image is referenced by path and decoded only on demand
/// (geoposed::images: load_image), so streaming a session does not hold images.
struct CameraFrame {
  TimestampNs t_ns = 0;        ///< middle of exposure, host clock, before timeshift_cam_imu
  std::uint64_t sequence = 0;  ///< 0-based index within the stream
  std::filesystem::path image_path;
};

/// One NMEA 0183 sentence exactly as received (no CR/LF), with its host receive time.
struct NmeaSentence {
  TimestampNs rx_ns = 0;  ///< host time of the line's last byte
  std::string text;
};

/// A PPS assert edge: the host time at which a UTC second started.
struct PpsEdge {
  TimestampNs t_ns = 0;
  std::uint64_t sequence = 0;
};

/// Ground-truth state of B in W (EuRoC state_groundtruth_estimate0 layout).
struct GroundTruthState {
  TimestampNs t_ns = 0;
  Eigen::Vector3d p_WB = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();
  std::optional<Eigen::Vector3d> v_WB;
  std::optional<Eigen::Vector3d> b_g;  ///< gyroscope bias [rad/s]
  std::optional<Eigen::Vector3d> b_a;  ///< accelerometer bias [m/s^2]
};

/// Any sample, as the session reader yields them in one merged time-ordered sequence.
using Sample =
    std::variant<ImuSample, MagSample, CameraFrame, NmeaSentence, PpsEdge, GroundTruthState>;

/// The host timestamp of any sample.
TimestampNs timestamp_of(const Sample& sample);

}  // namespace geoposed
