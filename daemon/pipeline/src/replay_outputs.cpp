#include "geoposed/pipeline/replay_outputs.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <fstream>

#include "geoposed/core/error.hpp"
#include "geoposed/core/tum.hpp"

namespace geoposed::pipeline {
namespace fs = std::filesystem;

void ReplayOutputs::on_filter_pose(const PoseEstimate& body, const fusion::FilterState& state) {
  filter_.push_back({StampedPose{body.t_ns, Pose{body.q_WX, body.p_WX}}, state});
}

void ReplayOutputs::on_camera_pose(const CameraFrame& frame, const PoseEstimate& camera) {
  (void)frame;
  camera_.push_back(StampedPose{camera.t_ns, Pose{camera.q_WX, camera.p_WX}});
}

void ReplayOutputs::on_gnss_fix(const GnssFix& fix, const std::optional<Eigen::Vector3d>& p_W) {
  if (p_W) gnss_.push_back(StampedPose{fix.t_ns, Pose{Eigen::Quaterniond::Identity(), *p_W}});
}

namespace {
template <typename Row, typename TimeOf>
std::vector<Row> sorted(std::vector<Row> rows, TimeOf time_of) {
  std::stable_sort(rows.begin(), rows.end(),
                   [&](const Row& a, const Row& b) { return time_of(a) < time_of(b); });
  return rows;
}
}  // namespace

void ReplayOutputs::write(const fs::path& dir) const {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw InputError(dir, "cannot create output directory: " + ec.message());

  const auto filter = sorted(std::vector<FilterRow>(filter_.begin(), filter_.end()),
                             [](const FilterRow& r) { return r.pose.t_ns; });
  std::vector<StampedPose> filter_poses;
  filter_poses.reserve(filter.size());
  for (const FilterRow& r : filter) filter_poses.push_back(r.pose);
  write_tum(dir / "filter.tum", filter_poses, "geoposed filter: T_W_B (W = ENU at the origin)");

  // filter_cov.csv: docs/conventions.md, "Error-state conventions".
  std::ofstream cov(dir / "filter_cov.csv", std::ios::binary);
  cov << "#timestamp [ns],upper triangle of the 15x15 error-state covariance, row-major, "
         "order [dp, dtheta, dv, db_g, db_a]\n";
  std::string line;
  for (const FilterRow& r : filter) {
    line = std::to_string(r.pose.t_ns);
    for (int i = 0; i < fusion::kErrorDim; ++i)
      for (int j = i; j < fusion::kErrorDim; ++j)
        fmt::format_to(std::back_inserter(line), ",{}", r.state.P(i, j));
    cov << line << '\n';
  }
  if (!cov) throw InputError(dir / "filter_cov.csv", "write failed");

  // filter_state.csv: the rest of the nominal state, for the 15-dof NEES (docs/bench.md).
  std::ofstream state(dir / "filter_state.csv", std::ios::binary);
  state << "#timestamp [ns],v_WB_x,v_WB_y,v_WB_z,b_g_x,b_g_y,b_g_z,b_a_x,b_a_y,b_a_z\n";
  for (const FilterRow& r : filter) {
    const auto& x = r.state.x;
    state << fmt::format("{},{},{},{},{},{},{},{},{},{}\n", r.pose.t_ns, x.v_WB.x(), x.v_WB.y(),
                         x.v_WB.z(), x.b_g.x(), x.b_g.y(), x.b_g.z(), x.b_a.x(), x.b_a.y(),
                         x.b_a.z());
  }
  if (!state) throw InputError(dir / "filter_state.csv", "write failed");

  write_tum(dir / "camera.tum", sorted(camera_, [](const StampedPose& p) { return p.t_ns; }),
            "geoposed camera: T_W_C (W = ENU at the origin), at t_cam + timeshift_cam_imu");
  write_tum(dir / "gnss.tum", sorted(gnss_, [](const StampedPose& p) { return p.t_ns; }),
            "geoposed GNSS fixes: antenna position in W, identity orientation");
}

}  // namespace geoposed::pipeline
