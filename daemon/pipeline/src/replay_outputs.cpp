#include "geoposed/pipeline/replay_outputs.hpp"

#include <fmt/format.h>

#include <algorithm>

#include "geoposed/core/error.hpp"
#include "geoposed/core/tum.hpp"

namespace geoposed::pipeline {
namespace fs = std::filesystem;

void ReplayOutputs::File::open(const fs::path& p) {
  path = p;
  out.open(p, std::ios::binary);
  if (!out) throw InputError(p, "cannot write");
}

void ReplayOutputs::File::check() {
  if (!out) throw InputError(path, "write failed");
}

namespace {
void write_tum_row(std::ofstream& out, TimestampNs t, const Pose& pose) {
  out << format_tum_line(StampedPose{t, pose}) << '\n';
}
}  // namespace

ReplayOutputs::ReplayOutputs(const fs::path& dir, DurationNs reorder_window,
                             bool camera_from_slam)
    : filter_(reorder_window,
              [this](TimestampNs t, const FilterRow& r) { write_filter_row(t, r); }),
      camera_(reorder_window,
              [this](TimestampNs t, const Pose& p) { write_tum_row(camera_tum_.out, t, p); }),
      gnss_(reorder_window,
            [this](TimestampNs t, const Pose& p) { write_tum_row(gnss_tum_.out, t, p); }),
      camera_from_slam_(camera_from_slam) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw InputError(dir, "cannot create output directory: " + ec.message());

  filter_tum_.open(dir / "filter.tum");
  write_tum_header(filter_tum_.out, "geoposed filter: T_W_B (W = ENU at the origin)");
  // filter_cov.csv: docs/conventions.md, "Error-state conventions".
  filter_cov_.open(dir / "filter_cov.csv");
  filter_cov_.out << "#timestamp [ns],upper triangle of the 15x15 error-state covariance, "
                     "row-major, order [dp, dtheta, dv, db_g, db_a]\n";
  // filter_state.csv: the rest of the nominal state, for the 15-dof NEES (docs/bench.md).
  filter_state_.open(dir / "filter_state.csv");
  filter_state_.out << "#timestamp [ns],v_WB_x,v_WB_y,v_WB_z,b_g_x,b_g_y,b_g_z,b_a_x,b_a_y,b_a_z\n";
  if (camera_from_slam) {
    camera_final_path_ = dir / "camera.tum";
    camera_tum_.open(dir / "camera_live.tum");
    write_tum_header(camera_tum_.out,
                     "geoposed camera, live (causal): T_W_C (W = ENU at the origin), at t_cam + "
                     "timeshift_cam_imu; SLAM's pose as reported where it tracked the frame, "
                     "else the filter's");
  } else {
    camera_tum_.open(dir / "camera.tum");
    write_tum_header(camera_tum_.out,
                     "geoposed camera: T_W_C (W = ENU at the origin), at t_cam + "
                     "timeshift_cam_imu");
  }
  filter_position_.open(dir / "filter_position.csv");
  filter_position_.out << "#timestamp [ns],p_WB_x,p_WB_y,p_WB_z,v_WB_x,v_WB_y,v_WB_z,"
                          "upper triangle of the 3x3 position covariance (xx,xy,xz,yy,yz,zz),"
                          "upper triangle of the 3x3 velocity covariance; the body's position "
                          "and velocity from GNSS alone before the filter is initialised "
                          "(orientation not valid); velocity fields empty when unknown\n";
  gnss_tum_.open(dir / "gnss.tum");
  write_tum_header(gnss_tum_.out,
                   "geoposed GNSS fixes: antenna position in W, identity orientation");
}

void ReplayOutputs::on_filter_pose(const PoseEstimate& body, const fusion::FilterState& state) {
  filter_.push(body.t_ns, FilterRow{Pose{body.q_WX, body.p_WX}, state});
  ++filter_rows_;
}

void ReplayOutputs::on_position_estimate(const PoseEstimate& body) {
  line_ = fmt::format("{},{},{},{}", body.t_ns, body.p_WX.x(), body.p_WX.y(), body.p_WX.z());
  if (body.v_WX) {
    fmt::format_to(std::back_inserter(line_), ",{},{},{}", body.v_WX->x(), body.v_WX->y(),
                   body.v_WX->z());
  } else {
    line_ += ",,,";
  }
  const auto upper = [&](const std::optional<Eigen::Matrix3d>& C) {
    for (int i = 0; i < 3; ++i)
      for (int j = i; j < 3; ++j) {
        if (C) {
          fmt::format_to(std::back_inserter(line_), ",{}", (*C)(i, j));
        } else {
          line_ += ',';
        }
      }
  };
  std::optional<Eigen::Matrix3d> cov_p;
  if (body.covariance) cov_p = Eigen::Matrix3d(body.covariance->topLeftCorner<3, 3>());
  upper(cov_p);
  upper(body.v_WX ? body.v_covariance : std::nullopt);
  filter_position_.out << line_ << '\n';
  ++position_rows_;
  filter_position_.check();
}

void ReplayOutputs::on_camera_pose(const CameraFrame& frame, const PoseEstimate& camera) {
  (void)frame;
  if (camera_from_slam_) return;
  camera_.push(camera.t_ns, Pose{camera.q_WX, camera.p_WX});
  ++camera_rows_;
  camera_tum_.check();
}

void ReplayOutputs::on_slam_frame(const CameraFrame& frame, const PoseEstimate& filter_camera,
                                  const std::optional<PoseEstimate>& slam_camera) {
  (void)frame;
  if (!slam_camera && !filter_camera.initialised) return;  // no pose at all for this frame
  const PoseEstimate& c = slam_camera ? *slam_camera : filter_camera;
  const Pose T_W_C{c.q_WX, c.p_WX};
  camera_.push(c.t_ns, T_W_C);
  ++camera_rows_;
  CameraRow row{c.t_ns, T_W_C, std::nullopt, Pose{}};
  if (slam_camera) {
    ++camera_slam_rows_;
    // The newest keyframe so far (by time: a new map's keyframes are newer than every
    // retired one, so this is the current map's).
    if (!keyframe_pose_.empty()) {
      const auto& [kf_t, T_W_KF] = *keyframe_pose_.rbegin();
      row.keyframe_t = kf_t;
      row.T_KF_C = T_W_KF.inverse() * T_W_C;
    }
  }
  camera_final_rows_.push_back(row);
  camera_tum_.check();
}

void ReplayOutputs::on_keyframe(const PoseEstimate& keyframe) {
  if (!camera_from_slam_) return;
  keyframe_pose_.insert_or_assign(keyframe.t_ns, Pose{keyframe.q_WX, keyframe.p_WX});
}

void ReplayOutputs::write_final_camera() {
  std::stable_sort(camera_final_rows_.begin(), camera_final_rows_.end(),
                   [](const CameraRow& a, const CameraRow& b) { return a.t_ns < b.t_ns; });
  File file;
  file.open(camera_final_path_);
  write_tum_header(file.out,
                   "geoposed camera, final: T_W_C (W = ENU at the origin), at t_cam + "
                   "timeshift_cam_imu; a keyframe's final pose; where SLAM tracked the frame, "
                   "its pose relative to the newest keyframe then, on that keyframe's final "
                   "pose; else the filter's");
  for (const CameraRow& r : camera_final_rows_) {
    Pose T_W_C = r.T_W_C;
    if (const auto kf = keyframe_pose_.find(r.t_ns); kf != keyframe_pose_.end()) {
      // The frame became a keyframe (also the first keyframe of a map, which SLAM had no
      // pose for when it came): its final pose is the keyframe's.
      T_W_C = kf->second;
      ++camera_reanchored_rows_;
    } else if (r.keyframe_t) {
      T_W_C = keyframe_pose_.at(*r.keyframe_t) * r.T_KF_C;
      ++camera_reanchored_rows_;
    }
    write_tum_row(file.out, r.t_ns, T_W_C);
  }
  file.out.close();
  file.check();
}

void ReplayOutputs::on_gnss_fix(const GnssFix& fix, const std::optional<Eigen::Vector3d>& p_W) {
  if (!p_W) return;
  gnss_.push(fix.t_ns, Pose{Eigen::Quaterniond::Identity(), *p_W});
  ++gnss_rows_;
  gnss_tum_.check();
}

void ReplayOutputs::write_filter_row(TimestampNs t, const FilterRow& r) {
  write_tum_row(filter_tum_.out, t, r.pose);
  line_ = std::to_string(t);
  for (int i = 0; i < fusion::kCoreDim; ++i)
    for (int j = i; j < fusion::kCoreDim; ++j)
      fmt::format_to(std::back_inserter(line_), ",{}", r.state.P(i, j));
  filter_cov_.out << line_ << '\n';
  const auto& x = r.state.x;
  filter_state_.out << fmt::format("{},{},{},{},{},{},{},{},{},{}\n", t, x.v_WB.x(), x.v_WB.y(),
                                   x.v_WB.z(), x.b_g.x(), x.b_g.y(), x.b_g.z(), x.b_a.x(),
                                   x.b_a.y(), x.b_a.z());
  filter_tum_.check();
  filter_cov_.check();
  filter_state_.check();
}

void ReplayOutputs::finish() {
  filter_.flush();
  camera_.flush();
  gnss_.flush();
  for (File* f : {&filter_tum_, &filter_cov_, &filter_state_, &camera_tum_, &gnss_tum_,
                  &filter_position_}) {
    f->out.close();
    f->check();
  }
  if (camera_from_slam_) write_final_camera();
}

std::uint64_t ReplayOutputs::late_rows() const {
  return filter_.late() + camera_.late() + gnss_.late();
}

std::size_t ReplayOutputs::max_held_rows() const {
  return std::max({filter_.max_size(), camera_.max_size(), gnss_.max_size()});
}

}  // namespace geoposed::pipeline
