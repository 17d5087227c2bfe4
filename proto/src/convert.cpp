#include "geoposed/proto/convert.hpp"

namespace geoposed::proto {
namespace {

v1::Vector3 vec(const Eigen::Vector3d& v) {
  v1::Vector3 m;
  m.set_x(v.x());
  m.set_y(v.y());
  m.set_z(v.z());
  return m;
}

Eigen::Vector3d vec(const v1::Vector3& m) { return {m.x(), m.y(), m.z()}; }

v1::Quaternion quat(const Eigen::Quaterniond& q) {
  v1::Quaternion m;
  m.set_w(q.w());
  m.set_x(q.x());
  m.set_y(q.y());
  m.set_z(q.z());
  return m;
}

}  // namespace

v1::Geodetic to_message(const Geodetic& g) {
  v1::Geodetic m;
  m.set_latitude_deg(g.latitude_deg);
  m.set_longitude_deg(g.longitude_deg);
  m.set_height_m(g.height_m);
  return m;
}

Geodetic from_message(const v1::Geodetic& g) {
  return {g.latitude_deg(), g.longitude_deg(), g.height_m()};
}

v1::Pose to_message(const PoseEstimate& e, const EnuFrame& world,
                    std::optional<std::int64_t> utc_minus_host_ns, GnssQuality gnss_quality) {
  v1::Pose m;
  m.set_t_ns(e.t_ns);
  if (utc_minus_host_ns) m.set_utc_unix_ns(e.t_ns + *utc_minus_host_ns);
  m.set_frame(e.frame == PoseFrame::kCamera ? v1::FRAME_CAMERA : v1::FRAME_BODY);
  m.set_source(static_cast<v1::Source>(static_cast<int>(e.source)));
  *m.mutable_position() = to_message(world.to_geodetic(e.p_WX));
  *m.mutable_p_w() = vec(e.p_WX);
  *m.mutable_q_w_frame() = quat(e.q_WX.normalized());
  if (e.covariance) {
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < 6; ++c) m.add_covariance((*e.covariance)(r, c));
  }
  if (e.v_WX) *m.mutable_v_w() = vec(*e.v_WX);
  if (e.v_covariance) {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) m.add_v_covariance((*e.v_covariance)(r, c));
  }
  v1::Validity* valid = m.mutable_validity();
  valid->set_position(true);
  valid->set_velocity(e.v_WX.has_value());
  valid->set_orientation(e.orientation_valid);
  m.set_initialised(e.initialised);
  m.set_gnss_quality(static_cast<v1::GnssQuality>(static_cast<int>(gnss_quality)));
  return m;
}

PoseEstimate from_message(const v1::Pose& m) {
  PoseEstimate e;
  e.t_ns = m.t_ns();
  e.frame = m.frame() == v1::FRAME_CAMERA ? PoseFrame::kCamera : PoseFrame::kBody;
  e.source = static_cast<PoseSource>(static_cast<int>(m.source()));
  e.p_WX = vec(m.p_w());
  e.q_WX = Eigen::Quaterniond(m.q_w_frame().w(), m.q_w_frame().x(), m.q_w_frame().y(),
                              m.q_w_frame().z());
  if (m.covariance_size() == 36) {
    Eigen::Matrix<double, 6, 6> P;
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < 6; ++c) P(r, c) = m.covariance(6 * r + c);
    e.covariance = P;
  }
  if (m.has_v_w()) e.v_WX = vec(m.v_w());
  if (m.v_covariance_size() == 9) {
    Eigen::Matrix3d C;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) C(r, c) = m.v_covariance(3 * r + c);
    e.v_covariance = C;
  }
  e.initialised = m.initialised();
  // A 1.0 server sends no validity: everything it sends is valid.
  e.orientation_valid = !m.has_validity() || m.validity().orientation();
  if (m.has_validity() && !m.validity().velocity()) e.v_WX.reset();
  return e;
}

v1::KeyframePose to_keyframe_message(const PoseEstimate& e, const EnuFrame& world,
                                     std::optional<std::int64_t> utc_minus_host_ns) {
  v1::KeyframePose m;
  m.set_keyframe_id(e.keyframe_id);
  m.set_revision(e.revision);
  *m.mutable_pose() = to_message(e, world, utc_minus_host_ns);
  return m;
}

v1::GnssFix to_message(const GnssFix& f) {
  v1::GnssFix m;
  m.set_t_ns(f.t_ns);
  m.set_rx_ns(f.rx_ns);
  if (f.utc_unix_ns) m.set_utc_unix_ns(*f.utc_unix_ns);
  m.set_utc_time_of_day_ns(f.utc_time_of_day_ns);
  m.set_mode(static_cast<std::uint32_t>(f.mode));
  m.set_quality(static_cast<v1::GnssQuality>(static_cast<int>(f.quality)));
  *m.mutable_position() = to_message(f.position);
  if (f.altitude_msl_m) m.set_altitude_msl_m(*f.altitude_msl_m);
  if (f.geoid_separation_m) m.set_geoid_separation_m(*f.geoid_separation_m);
  if (f.cov_enu)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) m.add_cov_enu((*f.cov_enu)(r, c));
  if (f.speed_mps) m.set_speed_mps(*f.speed_mps);
  if (f.track_deg) m.set_track_deg(*f.track_deg);
  if (f.climb_mps) m.set_climb_mps(*f.climb_mps);
  if (f.hdop) m.set_hdop(*f.hdop);
  if (f.vdop) m.set_vdop(*f.vdop);
  if (f.pdop) m.set_pdop(*f.pdop);
  if (f.satellites_used) m.set_satellites_used(static_cast<std::uint32_t>(*f.satellites_used));
  m.set_pps_timed(f.time_source == GnssTimeSource::kPps);
  return m;
}

GnssFix from_message(const v1::GnssFix& m) {
  GnssFix f;
  f.t_ns = m.t_ns();
  f.rx_ns = m.rx_ns();
  if (m.has_utc_unix_ns()) f.utc_unix_ns = m.utc_unix_ns();
  f.utc_time_of_day_ns = m.utc_time_of_day_ns();
  f.mode = static_cast<GnssFixMode>(m.mode() <= 3 ? m.mode() : 0);
  f.quality = static_cast<GnssQuality>(m.quality() >= 0 && m.quality() <= 8 ? m.quality() : 0);
  f.position = from_message(m.position());
  if (m.has_altitude_msl_m()) f.altitude_msl_m = m.altitude_msl_m();
  if (m.has_geoid_separation_m()) f.geoid_separation_m = m.geoid_separation_m();
  if (m.cov_enu_size() == 9) {
    Eigen::Matrix3d P;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) P(r, c) = m.cov_enu(3 * r + c);
    f.cov_enu = P;
  }
  if (m.has_speed_mps()) f.speed_mps = m.speed_mps();
  if (m.has_track_deg()) f.track_deg = m.track_deg();
  if (m.has_climb_mps()) f.climb_mps = m.climb_mps();
  if (m.has_hdop()) f.hdop = m.hdop();
  if (m.has_vdop()) f.vdop = m.vdop();
  if (m.has_pdop()) f.pdop = m.pdop();
  if (m.has_satellites_used()) f.satellites_used = static_cast<int>(m.satellites_used());
  f.time_source = m.pps_timed() ? GnssTimeSource::kPps : GnssTimeSource::kReceiveTime;
  return f;
}

v1::CameraCalibration to_message(const CameraCalibration& c, const std::string& camera_name) {
  v1::CameraCalibration m;
  m.set_camera_name(camera_name);
  m.set_camera_model(c.camera_model);
  m.set_fu(c.fu);
  m.set_fv(c.fv);
  m.set_pu(c.pu);
  m.set_pv(c.pv);
  m.set_distortion_model(to_string(c.distortion_model));
  for (double k : c.distortion_coeffs) m.add_distortion_coeffs(k);
  m.set_width(static_cast<std::uint32_t>(c.width));
  m.set_height(static_cast<std::uint32_t>(c.height));
  *m.mutable_q_c_b() = quat(Eigen::Quaterniond(c.T_cam_imu.rotation()).normalized());
  *m.mutable_p_c_b() = vec(c.T_cam_imu.translation());
  m.set_timeshift_cam_imu_s(c.timeshift_cam_imu_s);
  m.set_rate_hz(c.rate_hz);
  return m;
}

}  // namespace geoposed::proto
