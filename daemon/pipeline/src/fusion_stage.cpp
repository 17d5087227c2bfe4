#include "geoposed/pipeline/fusion_stage.hpp"

#include <algorithm>
#include <cmath>

namespace geoposed::pipeline {
namespace {
/// Real-time use: an epoch ends kPipelineIdleCompleteNs after its last sentence, unless
/// configured otherwise.
drivers::nmea::EpochAssemblerConfig with_idle_completion(drivers::nmea::EpochAssemblerConfig c) {
  if (!c.idle_complete_ns) c.idle_complete_ns = drivers::nmea::kPipelineIdleCompleteNs;
  return c;
}

/// The pose estimate of a frame X rigidly attached to B (T_B_X), from the body's: the
/// pose composed, the covariance carried to first order (PoseEstimate's convention,
/// [dp (W), dtheta (in the frame)]): dtheta_X = R_XB dtheta_B,
/// dp_X = dp_B - R_WB [p_BX]x dtheta_B.
PoseEstimate attached_frame_estimate(const PoseEstimate& body, const Pose& T_B_X) {
  PoseEstimate x = body;
  const Pose T_W_X = Pose{body.q_WX, body.p_WX} * T_B_X;
  x.p_WX = T_W_X.p;
  x.q_WX = T_W_X.q;
  if (body.covariance) {
    const Eigen::Vector3d& p = T_B_X.p;
    Eigen::Matrix3d p_BX_x;
    p_BX_x << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
    Eigen::Matrix<double, 6, 6> J = Eigen::Matrix<double, 6, 6>::Zero();
    J.topLeftCorner<3, 3>().setIdentity();
    J.topRightCorner<3, 3>() = -body.q_WX.normalized().toRotationMatrix() * p_BX_x;
    J.bottomRightCorner<3, 3>() = T_B_X.q.conjugate().toRotationMatrix();
    x.covariance = J * *body.covariance * J.transpose();
  }
  return x;
}
}  // namespace

const char* to_string(OriginSource source) {
  switch (source) {
    case OriginSource::kSession:
      return "session";
    case OriginSource::kFirstFix:
      return "first_gnss_fix";
    case OriginSource::kConfig:
      return "config";
  }
  return "";
}

DurationNs output_reorder_window_ns(const FusionStageConfig& config) {
  // The estimator's configuration as start_estimator() builds it (the world frame does
  // not change the history).
  fusion::EstimatorConfig ec =
      fusion::EstimatorConfig::from_calibration(config.calibration, EnuFrame(Geodetic{}));
  if (config.tune) config.tune(ec);
  const double span_s =
      static_cast<double>(fusion::Estimator::history_capacity(ec)) / std::max(ec.imu_rate_hz, 1.0);
  return from_seconds(2.0 * span_s + 1.0);
}

FusionStage::FusionStage(FusionStageConfig config, PoseSink& sink)
    : config_(std::move(config)), sink_(sink), nmea_(with_idle_completion(config_.nmea)) {
  if (config_.calibration.cam0) {
    T_B_C_ = Pose::from_isometry(config_.calibration.cam0->T_cam_imu.inverse());
    timeshift_cam_imu_ns_ = from_seconds(config_.calibration.cam0->timeshift_cam_imu_s);
  }
  if (config_.pose_rate_hz > 0)
    pose_period_ns_ = std::max<DurationNs>(1, std::llround(1e9 / config_.pose_rate_hz));
  if (config_.origin) {
    origin_source_ = config_.origin_source;
    start_estimator(*config_.origin);
  }
}

void FusionStage::start_estimator(const Geodetic& origin) {
  origin_ = origin;
  world_.emplace(origin);
  fusion::EstimatorConfig ec =
      fusion::EstimatorConfig::from_calibration(config_.calibration, *world_);
  if (config_.tune) config_.tune(ec);
  estimator_ = std::make_unique<fusion::Estimator>(ec);
}

void FusionStage::process(const Sample& sample) {
  if (const auto* imu = std::get_if<ImuSample>(&sample)) {
    ++stats_.imu_samples;
    // Host time has advanced: a GNSS epoch whose sentences have stopped is complete.
    fixes_.clear();
    nmea_.tick(imu->t_ns, fixes_);
    for (const GnssFix& fix : fixes_) on_fix(fix);
    if (!estimator_) {
      ++stats_.imu_before_origin;
      sink_.on_unposed_imu(*imu);
      return;
    }
    if (!estimator_->initialised()) sink_.on_unposed_imu(*imu);
    estimator_->add_imu(*imu);
    // (a sample the estimator rejected leaves its state at an older time: no pose)
    if (estimator_->initialised() && estimator_->state().x.t_ns == imu->t_ns &&
        (on_pose_grid(imu->t_ns) || config_.pose_at_imu)) {
      const fusion::FilterState& state = estimator_->state();
      sink_.on_filter_pose(fusion::Estimator::to_pose_estimate(state, true), state);
      ++stats_.filter_poses;
    }
  } else if (const auto* mag = std::get_if<MagSample>(&sample)) {
    ++stats_.mag_samples;
    if (estimator_) estimator_->add_mag(*mag);
  } else if (const auto* nmea = std::get_if<NmeaSentence>(&sample)) {
    ++stats_.nmea_sentences;
    fixes_.clear();
    nmea_.add_sentence(*nmea, fixes_);
    for (const GnssFix& fix : fixes_) on_fix(fix);
  } else if (const auto* pps = std::get_if<PpsEdge>(&sample)) {
    ++stats_.pps_edges;
    nmea_.add_pps(*pps);
  } else if (const auto* frame = std::get_if<CameraFrame>(&sample)) {
    ++stats_.frames;
    // The frame was exposed at t_cam on the camera's clock, t_imu = t_cam + timeshift.
    const TimestampNs t_imu = frame->t_ns + timeshift_cam_imu_ns_;
    // (a frame older than the yaw's alignment has no valid orientation either)
    if (!estimator_ || !estimator_->orientation_valid_at(t_imu)) {
      sink_.on_unposed_frame(*frame, t_imu);
      return;
    }
    const auto state = estimator_->state_at(t_imu);
    if (!state) return;
    const PoseEstimate body = fusion::Estimator::to_pose_estimate(*state, true);
    sink_.on_filter_pose(body, *state);
    ++stats_.filter_poses;
    PoseEstimate camera = attached_frame_estimate(body, T_B_C_);
    camera.frame = PoseFrame::kCamera;
    camera.t_ns = t_imu;
    sink_.on_camera_pose(*frame, camera);
    ++stats_.frames_posed;
  }
}

void FusionStage::on_fix(const GnssFix& fix) {
  ++stats_.gnss_fixes;
  std::optional<Eigen::Vector3d> p_W;
  if (fix.has_position()) {
    ++stats_.gnss_fixes_with_position;
    if (!estimator_) {
      origin_source_ = OriginSource::kFirstFix;
      start_estimator(fix.position);
    }
    // A 2D fix without any height reports none (NaN): gnss.tum gets 3D positions only.
    const Eigen::Vector3d p = world_->to_enu(fix.position);
    if (p.allFinite()) p_W = p;
  }
  sink_.on_gnss_fix(fix, p_W);
  if (!estimator_) return;
  estimator_->add_gnss(fix);
  if (config_.on_fix_trace) config_.on_fix_trace(fix, *estimator_);
  // A fix older than the yaw's alignment (by its latency) gets the position estimate:
  // its state still has the unaligned yaw.
  if (fix.has_position() && estimator_->orientation_valid_at(fix.t_ns)) {
    emit_filter_pose(fix.t_ns);
  } else if (fix.has_position()) {
    // Not initialised (yaw not yet observable): what GNSS determines, from the first fix
    // on. Running unaligned (its yaw held until the calibrated heading or the GSF aligns
    // it): the filter's own position and velocity at the fix. Not running yet: the fix
    // alone, only when this fix was usable (else the estimate is an older fix's).
    const auto e = estimator_->position_estimate(fix.t_ns);
    if (e && e->t_ns == fix.t_ns) {
      sink_.on_position_estimate(*e);
      ++stats_.position_estimates;
    }
  }
}

bool FusionStage::on_pose_grid(TimestampNs t) {
  if (pose_period_ns_ == 0 || t < next_grid_pose_ns_) return false;
  next_grid_pose_ns_ = (t / pose_period_ns_ + 1) * pose_period_ns_;
  return true;
}

void FusionStage::emit_filter_pose(TimestampNs t) {
  const auto state = estimator_->state_at(t);
  if (!state) return;
  sink_.on_filter_pose(fusion::Estimator::to_pose_estimate(*state, true), *state);
  ++stats_.filter_poses;
}

void FusionStage::add_pose(const fusion::PoseMeasurement& m) {
  if (estimator_) estimator_->add_pose(m);
}

void FusionStage::finish() {
  fixes_.clear();
  nmea_.flush(fixes_);
  for (const GnssFix& fix : fixes_) on_fix(fix);
}

}  // namespace geoposed::pipeline
