// ReplayOutputs writes the result files as rows come, through a bounded ReorderBuffer:
// the files must be exactly what sorting every row at the end gives (the algorithm it
// replaced, kept here as the reference), and the buffer must stay bounded.

#include "geoposed/pipeline/replay_outputs.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <random>

#include "geoposed/core/error.hpp"
#include "geoposed/core/tum.hpp"
#include "temp_dir.hpp"

namespace geoposed::pipeline {
namespace {

using testing::read_file;
using testing::TempDir;

constexpr TimestampNs kT0 = 1'403'636'579'763'555'584;
constexpr TimestampNs kImuPeriod = 5'000'000;  // 200 Hz

TEST(ReorderBuffer, StaysBoundedAndWritesEveryRowInStableTimeOrder) {
  // A long stream in time order with late rows mixed in (up to the window late, as GNSS
  // fix poses are), and runs of equal times.
  constexpr DurationNs kWindow = 3'000'000'000;
  std::vector<std::pair<TimestampNs, int>> written;
  ReorderBuffer<int> buffer(kWindow, [&](TimestampNs t, const int& id) {
    written.push_back({t, id});
  });
  std::vector<std::pair<TimestampNs, int>> pushed;
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<TimestampNs> lateness(0, kWindow);
  TimestampNs t = kT0;
  for (int id = 0; id < 200'000; ++id) {
    TimestampNs row_t = t;
    if (id % 37 == 0)
      row_t = std::max(kT0, t - lateness(rng));  // a late row
    else if (id % 11 != 0)
      t += kImuPeriod;  // else: same time as before
    buffer.push(row_t, id);
    pushed.push_back({row_t, id});
  }
  // Bounded by the window: at most the in-order rows of one window plus the late ones
  // among them, whatever the length of the input.
  const std::size_t per_window = kWindow / kImuPeriod;
  EXPECT_LE(buffer.max_size(), per_window * 2);
  EXPECT_GE(written.size(), pushed.size() - per_window * 2) << "rows held instead of written";
  buffer.flush();
  EXPECT_EQ(buffer.size(), 0u);
  EXPECT_EQ(buffer.late(), 0u);
  // Complete and in the order a stable sort gives.
  std::stable_sort(pushed.begin(), pushed.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  EXPECT_TRUE(written == pushed);
}

TEST(ReorderBuffer, ARowLaterThanTheWindowIsWrittenAndCounted) {
  std::vector<TimestampNs> written;
  ReorderBuffer<int> buffer(1'000, [&](TimestampNs t, const int&) { written.push_back(t); });
  for (TimestampNs t = 0; t <= 10'000; t += 100) buffer.push(t, 0);
  buffer.push(5'000, 1);  // 5 windows late: earlier than rows already written
  EXPECT_EQ(buffer.late(), 1u);
  buffer.push(8'950, 2);  // late, but within the window: put in its place
  EXPECT_EQ(buffer.late(), 1u);
  buffer.flush();
  EXPECT_EQ(written.size(), 101u + 2u);
  EXPECT_EQ(std::count(written.begin(), written.end(), 5'000), 2);
  EXPECT_TRUE(
      std::is_sorted(written.begin() + static_cast<long>(written.size()) - 12, written.end()));
}

// ------------------------------------------------------------------ ReplayOutputs

struct FilterRow {
  StampedPose pose;
  fusion::FilterState state;
};

/// The files as ReplayOutputs wrote them before it streamed: all rows kept, stable-sorted
/// by time at the end, written in one go.
void write_reference(const std::filesystem::path& dir, std::vector<FilterRow> filter,
                     std::vector<StampedPose> camera, std::vector<StampedPose> gnss) {
  const auto by_time = [](const auto& a, const auto& b) { return a.t_ns < b.t_ns; };
  std::stable_sort(filter.begin(), filter.end(), [](const FilterRow& a, const FilterRow& b) {
    return a.pose.t_ns < b.pose.t_ns;
  });
  std::stable_sort(camera.begin(), camera.end(), by_time);
  std::stable_sort(gnss.begin(), gnss.end(), by_time);
  std::vector<StampedPose> poses;
  for (const FilterRow& r : filter) poses.push_back(r.pose);
  write_tum(dir / "filter.tum", poses, "geoposed filter: T_W_B (W = ENU at the origin)");
  std::ofstream cov(dir / "filter_cov.csv", std::ios::binary);
  cov << "#timestamp [ns],upper triangle of the 15x15 error-state covariance, row-major, "
         "order [dp, dtheta, dv, db_g, db_a]\n";
  for (const FilterRow& r : filter) {
    std::string line = std::to_string(r.pose.t_ns);
    for (int i = 0; i < fusion::kCoreDim; ++i)
      for (int j = i; j < fusion::kCoreDim; ++j)
        fmt::format_to(std::back_inserter(line), ",{}", r.state.P(i, j));
    cov << line << '\n';
  }
  std::ofstream state(dir / "filter_state.csv", std::ios::binary);
  state << "#timestamp [ns],v_WB_x,v_WB_y,v_WB_z,b_g_x,b_g_y,b_g_z,b_a_x,b_a_y,b_a_z\n";
  for (const FilterRow& r : filter) {
    const auto& x = r.state.x;
    state << fmt::format("{},{},{},{},{},{},{},{},{},{}\n", r.pose.t_ns, x.v_WB.x(), x.v_WB.y(),
                         x.v_WB.z(), x.b_g.x(), x.b_g.y(), x.b_g.z(), x.b_a.x(), x.b_a.y(),
                         x.b_a.z());
  }
  write_tum(dir / "camera.tum", camera,
            "geoposed camera: T_W_C (W = ENU at the origin), at t_cam + timeshift_cam_imu");
  write_tum(dir / "gnss.tum", gnss,
            "geoposed GNSS fixes: antenna position in W, identity orientation");
}

TEST(ReplayOutputs, FilesEqualSortingAllRowsAtTheEnd) {
  // A live-like production order: a filter pose at every IMU sample and camera frame,
  // a GNSS fix (gnss row + filter pose at the fix time) produced 0.3 to 2 s late.
  constexpr DurationNs kWindow = 6'000'000'000;
  TempDir streamed, reference;
  ReplayOutputs outputs(streamed.path(), kWindow);
  std::vector<FilterRow> filter;
  std::vector<StampedPose> camera, gnss;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n01;
  std::uniform_int_distribution<TimestampNs> delay(300'000'000, 2'000'000'000);
  const auto random_state = [&](TimestampNs t) {
    fusion::FilterState s;
    s.x.t_ns = t;
    s.x.p_WB = {n01(rng), n01(rng), n01(rng)};
    s.x.v_WB = {n01(rng), n01(rng), n01(rng)};
    s.x.q_WB = Eigen::Quaterniond(n01(rng), n01(rng), n01(rng), n01(rng)).normalized();
    s.x.b_g = {n01(rng) * 1e-3, n01(rng) * 1e-3, n01(rng) * 1e-3};
    s.x.b_a = {n01(rng) * 1e-2, n01(rng) * 1e-2, n01(rng) * 1e-2};
    const Eigen::Matrix<double, fusion::kCoreDim, fusion::kCoreDim> A =
        Eigen::Matrix<double, fusion::kCoreDim, fusion::kCoreDim>::NullaryExpr(
            [&] { return n01(rng); });
    s.P.setIdentity();
    s.P.topLeftCorner<fusion::kCoreDim, fusion::kCoreDim>() = A * A.transpose() * 1e-4;
    return s;
  };
  const auto filter_pose = [&](const fusion::FilterState& s) {
    PoseEstimate body = fusion::Estimator::to_pose_estimate(s, true);
    outputs.on_filter_pose(body, s);
    filter.push_back({StampedPose{body.t_ns, Pose{body.q_WX, body.p_WX}}, s});
  };
  std::vector<TimestampNs> fixes_due;  // fix times, produced once the IMU passed them + delay
  std::vector<TimestampNs> fix_ready_at;
  for (int k = 0; k < 6'000; ++k) {  // 30 s at 200 Hz
    const TimestampNs t = kT0 + k * kImuPeriod;
    filter_pose(random_state(t));
    if (k % 10 == 3) {  // a camera frame at 20 Hz, between IMU samples
      const fusion::FilterState s = random_state(t + 1'234'567);
      filter_pose(s);
      PoseEstimate cam = fusion::Estimator::to_pose_estimate(s, true);
      cam.frame = PoseFrame::kCamera;
      outputs.on_camera_pose(CameraFrame{}, cam);
      camera.push_back(StampedPose{cam.t_ns, Pose{cam.q_WX, cam.p_WX}});
    }
    if (k % 200 == 100) {  // a GNSS epoch at 1 Hz
      fixes_due.push_back(t - 70'000'000);
      fix_ready_at.push_back(t + delay(rng));
    }
    while (!fix_ready_at.empty() && fix_ready_at.front() <= t) {
      GnssFix fix;
      fix.t_ns = fixes_due.front();
      const Eigen::Vector3d p_W(n01(rng), n01(rng), n01(rng));
      outputs.on_gnss_fix(fix, p_W);
      gnss.push_back(StampedPose{fix.t_ns, Pose{Eigen::Quaterniond::Identity(), p_W}});
      outputs.on_gnss_fix(fix, std::nullopt);  // a fix without position: no row
      filter_pose(random_state(fix.t_ns));
      fixes_due.erase(fixes_due.begin());
      fix_ready_at.erase(fix_ready_at.begin());
    }
  }
  outputs.finish();
  EXPECT_EQ(outputs.late_rows(), 0u);
  EXPECT_EQ(outputs.filter_rows(), filter.size());
  EXPECT_EQ(outputs.gnss_rows(), gnss.size());
  EXPECT_GT(gnss.size(), 25u);
  // Held: about one window of rows (~1300 filter rows), not the 7000 produced.
  EXPECT_LT(outputs.max_held_rows(), filter.size() / 3);
  write_reference(reference.path(), filter, camera, gnss);
  for (const char* f :
       {"filter.tum", "filter_cov.csv", "filter_state.csv", "camera.tum", "gnss.tum"}) {
    const std::string want = read_file(reference / f);
    EXPECT_GT(want.size(), 100u) << f;
    EXPECT_TRUE(read_file(streamed / f) == want) << f << " differs from the sorted reference";
  }
}

// Before the filter is initialised: position (and velocity) only, in their own file, with
// their covariances; filter.tum keeps full poses only (../shared/spec/cli.md).
TEST(ReplayOutputs, PositionOnlyEstimatesGoToFilterPositionCsv) {
  TempDir dir;
  ReplayOutputs outputs(dir.path(), 1'000'000'000);
  PoseEstimate e;
  e.t_ns = kT0;
  e.orientation_valid = false;
  e.p_WX = Eigen::Vector3d(1.5, -2.0, 0.25);
  Eigen::Matrix<double, 6, 6> C = Eigen::Matrix<double, 6, 6>::Zero();
  C.topLeftCorner<3, 3>() << 4, 0.5, 0, 0.5, 9, 0, 0, 0, 16;
  e.covariance = C;
  outputs.on_position_estimate(e);  // no velocity
  e.t_ns += 1'000'000'000;
  e.v_WX = Eigen::Vector3d(1.0, 0.0, 0.0);
  e.v_covariance = Eigen::Matrix3d::Identity() * 0.09;
  outputs.on_position_estimate(e);
  outputs.finish();
  EXPECT_EQ(outputs.position_rows(), 2u);
  EXPECT_EQ(outputs.filter_rows(), 0u);
  const std::string csv = read_file(dir / "filter_position.csv");
  const std::string t0 = std::to_string(kT0), t1 = std::to_string(kT0 + 1'000'000'000);
  EXPECT_NE(csv.find(t0 + ",1.5,-2,0.25,,,,4,0.5,0,9,0,16,,,,,,\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find(t1 + ",1.5,-2,0.25,1,0,0,4,0.5,0,9,0,16,0.09,0,0,0.09,0,0.09\n"),
            std::string::npos)
      << csv;
  // filter.tum: the header only (its rows would start with the time in seconds).
  EXPECT_EQ(read_file(dir / "filter.tum").find("1403636579"), std::string::npos);
}

TEST(ReplayOutputs, AnUnwritableDirectoryFailsAtTheStart) {
  TempDir dir;
  testing::write_file(dir / "file", "x");
  EXPECT_THROW(ReplayOutputs(dir / "file" / "out", 1'000'000'000), InputError);
}

}  // namespace
}  // namespace geoposed::pipeline
