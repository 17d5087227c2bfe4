// VisualSlam on a rendered session (simulated through the geoposed binary): the true
// camera poses, perturbed like a filter's (a slowly wandering offset plus jitter), are the
// priors, GNSS fixes the true antenna positions with noise. SLAM must track most frames,
// be closer to the truth than the priors in orientation, make keyframes, and survive a
// 3 s gap of black frames (lost, then a new map: a recovery).

#include <gtest/gtest.h>

#include <iostream>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <opencv2/core.hpp>
#include <random>
#include <sstream>

#include "geoposed/core/session.hpp"
#include "geoposed/core/session_reader.hpp"
#include "geoposed/images/session_images.hpp"
#include "geoposed/slam/visual_slam.hpp"
#include "run.hpp"
#include "temp_dir.hpp"

namespace geoposed::slam {
namespace {

constexpr double kDeg = 3.14159265358979 / 180.0;

struct Session {
  SessionCalibration calibration;
  std::vector<CameraFrame> frames;
  std::vector<GroundTruthState> truth;
};

Session read_session(const std::filesystem::path& dir) {
  Session s;
  SessionLayout layout = open_session(dir);
  s.calibration = layout.metadata.calibration;
  SessionReader reader(std::move(layout), SessionReader::Options{});
  while (auto sample = reader.next()) {
    if (const auto* f = std::get_if<CameraFrame>(&*sample)) s.frames.push_back(*f);
    if (const auto* g = std::get_if<GroundTruthState>(&*sample)) s.truth.push_back(*g);
  }
  return s;
}

/// The true body pose at t, interpolated between ground-truth rows.
Pose truth_at(const std::vector<GroundTruthState>& truth, TimestampNs t) {
  const auto it = std::lower_bound(truth.begin(), truth.end(), t,
                                   [](const GroundTruthState& g, TimestampNs x) { return g.t_ns < x; });
  if (it == truth.begin()) return Pose{it->q_WB, it->p_WB};
  if (it == truth.end()) return Pose{truth.back().q_WB, truth.back().p_WB};
  const GroundTruthState& a = *std::prev(it);
  const GroundTruthState& b = *it;
  const double u = static_cast<double>(t - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  return Pose{a.q_WB.slerp(u, b.q_WB).normalized(), (1 - u) * a.p_WB + u * b.p_WB};
}

double angle_deg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return Eigen::AngleAxisd(a.conjugate() * b).angle() / kDeg;
}

/// Filter-like errors: an offset that wanders (random walk) plus white jitter.
class PriorNoise {
 public:
  explicit PriorNoise(std::uint32_t seed) : rng_(seed) {}
  Pose perturb(const Pose& T_W_C) {
    for (int i = 0; i < 3; ++i) {
      // Stationary sigma of the offsets: 0.2 m, 0.4 deg per axis (time constant 5 s).
      dp_[i] = 0.98 * dp_[i] + 0.04 * n_(rng_);
      dtheta_[i] = 0.98 * dtheta_[i] + 0.08 * kDeg * n_(rng_);
    }
    const Eigen::Vector3d jp(0.05 * n_(rng_), 0.05 * n_(rng_), 0.05 * n_(rng_));
    const Eigen::Vector3d jt(0.4 * kDeg * n_(rng_), 0.4 * kDeg * n_(rng_), 0.4 * kDeg * n_(rng_));
    const Eigen::Vector3d theta = dtheta_ + jt;
    Pose out = T_W_C;
    out.p += dp_ + jp;
    if (theta.norm() > 0) out.q = (out.q * Eigen::Quaterniond(Eigen::AngleAxisd(theta.norm(), theta.normalized()))).normalized();
    return out;
  }

 private:
  std::mt19937 rng_;
  std::normal_distribution<double> n_{0.0, 1.0};
  Eigen::Vector3d dp_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d dtheta_ = Eigen::Vector3d::Zero();
};

struct RunResult {
  SlamStats stats;
  std::vector<SlamFrameResult> results;
  std::vector<double> prior_error_deg, slam_error_deg;  ///< tracked frames
  std::vector<double> prior_error_m, slam_error_m;
  std::map<std::uint64_t, std::vector<std::uint32_t>> revisions;  ///< by keyframe id
  std::vector<KeyframeUpdate> final_updates;
  std::vector<bool> black;  ///< the frame was replaced by a black image
};

/// Runs VisualSlam over the session; frames with black_from <= t < black_to are black.
/// prior_yaw_offset_rad: every prior also rotated by this about W's z (about the first
/// frame's camera centre), a yaw error the priors share, as the filter's do.
RunResult run_slam(const Session& s, TimestampNs black_from = 0, TimestampNs black_to = 0,
                   const VisualSlamConfig& config = {}, double prior_yaw_offset_rad = 0.0) {
  const CameraCalibration& cam = *s.calibration.cam0;
  const Eigen::Vector3d lever =
      s.calibration.gnss0 ? s.calibration.gnss0->p_imu_antenna : Eigen::Vector3d::Zero();
  VisualSlam slam(cam, lever, config);
  const Eigen::Quaterniond q_yaw(Eigen::AngleAxisd(prior_yaw_offset_rad, Eigen::Vector3d::UnitZ()));
  std::optional<Eigen::Vector3d> yaw_centre;
  const Pose T_B_C = Pose::from_isometry(cam.T_cam_imu).inverse();
  const auto shift = static_cast<DurationNs>(std::llround(cam.timeshift_cam_imu_s * 1e9));
  PriorNoise noise(7);
  std::mt19937 gnss_rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  RunResult out;
  TimestampNs next_fix = s.frames.front().t_ns;
  const auto record = [&](const std::vector<KeyframeUpdate>& ups) {
    for (const KeyframeUpdate& u : ups) out.revisions[u.keyframe_id].push_back(u.revision);
  };
  for (const CameraFrame& f : s.frames) {
    const TimestampNs t = f.t_ns + shift;
    const Pose T_W_B = truth_at(s.truth, t);
    // GNSS at 5 Hz: the antenna with 0.5 m noise.
    while (next_fix <= t) {
      const Pose T = truth_at(s.truth, next_fix);
      SlamGnssFix fix;
      fix.t_ns = next_fix;
      fix.p_W_antenna = T * lever + 0.5 * Eigen::Vector3d(n(gnss_rng), n(gnss_rng), n(gnss_rng));
      fix.cov_W = Eigen::Matrix3d::Identity() * 0.25;
      slam.add_gnss(fix);
      next_fix += 200'000'000;
    }
    const Pose T_W_C_true = T_W_B * T_B_C;
    Pose prior_pose = noise.perturb(T_W_C_true);
    if (!yaw_centre) yaw_centre = T_W_C_true.p;
    prior_pose.p = *yaw_centre + q_yaw * (prior_pose.p - *yaw_centre);
    prior_pose.q = (q_yaw * prior_pose.q).normalized();
    SlamFrame frame;
    frame.t_ns = t;
    frame.sequence = f.sequence;
    const bool black = t >= black_from && t < black_to;
    out.black.push_back(black);
    cv::Mat image = load_image(f);
    frame.image = black ? cv::Mat::zeros(image.size(), image.type()) : image;
    PoseEstimate prior;
    prior.t_ns = t;
    prior.frame = PoseFrame::kCamera;
    prior.p_WX = prior_pose.p;
    prior.q_WX = prior_pose.q;
    Eigen::Matrix<double, 6, 6> P = Eigen::Matrix<double, 6, 6>::Zero();
    P.diagonal() << 0.045, 0.045, 0.045, 1.1e-4, 1.1e-4, 1.1e-4;  // ~0.21 m, ~0.6 deg
    prior.covariance = P;
    prior.initialised = true;
    frame.prior = prior;
    SlamFrameResult r = slam.process(frame);
    record(r.keyframes);
    if (r.camera) {
      const Pose T{r.camera->q_WX, r.camera->p_WX};
      EXPECT_EQ(r.camera->source, PoseSource::kSlam);
      EXPECT_EQ(r.camera->t_ns, t);
      out.prior_error_deg.push_back(angle_deg(prior_pose.q, T_W_C_true.q));
      out.slam_error_deg.push_back(angle_deg(T.q, T_W_C_true.q));
      out.prior_error_m.push_back((prior_pose.p - T_W_C_true.p).norm());
      out.slam_error_m.push_back((T.p - T_W_C_true.p).norm());
    }
    out.results.push_back(std::move(r));
  }
  out.final_updates = slam.finish();
  record(out.final_updates);
  out.stats = slam.stats();
  return out;
}

std::string describe(const SlamStats& s) {
  std::ostringstream o;
  o << "frames " << s.frames << ", tracked " << s.frames_tracked << ", unusable "
    << s.frames_unusable << ", keyframes " << s.keyframes << ", maps " << s.maps << ", losses "
    << s.tracking_losses << ", recoveries " << s.recoveries << ", resets " << s.map_resets
    << ", gate rejections " << s.gate_rejections << ", culled " << s.points_culled;
  return o.str();
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0 : s / static_cast<double>(v.size());
}

class VisualSlamOnRenderedSession : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir;
    const auto r = testing::run({GEOPOSED_BINARY, "simulate", "--out", (*dir_ / "s").string(),
                                 "--scenario", "smoke", "--seed", "1", "--duration", "15"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    session_ = new Session(read_session(*dir_ / "s"));
  }
  static void TearDownTestSuite() {
    delete session_;
    delete dir_;
  }
  static testing::TempDir* dir_;
  static Session* session_;
};
testing::TempDir* VisualSlamOnRenderedSession::dir_ = nullptr;
Session* VisualSlamOnRenderedSession::session_ = nullptr;

TEST_F(VisualSlamOnRenderedSession, TracksMostFramesAndBeatsThePriorsInOrientation) {
  ASSERT_TRUE(session_->calibration.cam0);
  ASSERT_GT(session_->frames.size(), 100u);
  const RunResult r = run_slam(*session_);
  SCOPED_TRACE(describe(r.stats));
  const double n = static_cast<double>(session_->frames.size());
  // The walk starts standing still: the map needs parallax first (a few seconds); from the
  // first tracked frame on, SLAM tracks (nearly) every frame.
  std::size_t first = 0;
  while (first < r.results.size() && !r.results[first].camera) ++first;
  ASSERT_LT(first, r.results.size()) << "never tracked";
  const double after = static_cast<double>(r.results.size() - first);
  EXPECT_GT(static_cast<double>(r.stats.frames_tracked), 0.9 * after);
  EXPECT_GT(static_cast<double>(r.stats.frames_tracked), 0.5 * n);
  EXPECT_GE(r.stats.keyframes, 4u);
  EXPECT_EQ(r.stats.frames_unusable, 0u);
  ASSERT_FALSE(r.slam_error_deg.empty());
  const double prior_deg = mean(r.prior_error_deg), slam_deg = mean(r.slam_error_deg);
  std::cout << "tracked " << r.stats.frames_tracked << "/" << r.stats.frames << "; orientation error SLAM "
            << slam_deg << " deg, priors " << prior_deg << " deg; position SLAM "
            << mean(r.slam_error_m) << " m, priors " << mean(r.prior_error_m) << " m\n";
  EXPECT_LT(slam_deg, prior_deg) << "SLAM " << slam_deg << " deg, priors " << prior_deg << " deg";
  // Metric and in W: positions near the truth (the priors' errors are ~0.3 m).
  EXPECT_LT(mean(r.slam_error_m), 1.0) << "SLAM " << mean(r.slam_error_m) << " m, priors "
                                       << mean(r.prior_error_m) << " m";
  // Revisions rise per keyframe; finish() re-estimates every keyframe of the map.
  for (const auto& [id, revs] : r.revisions)
    for (std::size_t i = 1; i < revs.size(); ++i) EXPECT_GT(revs[i], revs[i - 1]) << id;
  EXPECT_EQ(r.final_updates.size(), r.stats.keyframes);
  EXPECT_EQ(r.stats.global_bas, 1u);
  EXPECT_EQ(r.stats.tracking_losses, 0u);
}

TEST_F(VisualSlamOnRenderedSession, ABlackGapLosesTrackingThenANewMapRecovers) {
  const TimestampNs t0 = session_->frames.front().t_ns;
  const TimestampNs from = t0 + 6 * kNanosecondsPerSecond, to = from + 3 * kNanosecondsPerSecond;
  const RunResult r = run_slam(*session_, from, to);
  SCOPED_TRACE(describe(r.stats));
  EXPECT_GE(r.stats.tracking_losses, 1u);
  EXPECT_GE(r.stats.map_resets, 1u);
  EXPECT_GE(r.stats.recoveries, 1u);
  EXPECT_GE(r.stats.frames_unusable, 25u);  // ~30 black frames at 10 Hz
  bool tracked_before = false, tracked_after = false;
  for (std::size_t i = 0; i < r.results.size(); ++i) {
    if (r.black[i]) {
      EXPECT_FALSE(r.results[i].camera) << "a SLAM pose from a black frame " << i;
      EXPECT_NE(r.results[i].state, TrackingState::kTracking) << i;
    } else if (r.results[i].camera) {
      (r.results[i].t_ns < from ? tracked_before : tracked_after) = true;
    }
  }
  EXPECT_TRUE(tracked_before);
  EXPECT_TRUE(tracked_after);
}

/// The mean yaw (about W's z) of the final keyframes' rotation errors, radians.
double final_keyframes_yaw(const Session& s, const RunResult& r) {
  const CameraCalibration& cam = *s.calibration.cam0;
  const Pose T_B_C = Pose::from_isometry(cam.T_cam_imu).inverse();
  double sum = 0;
  for (const KeyframeUpdate& u : r.final_updates) {
    const Eigen::Quaterniond q_true = (truth_at(s.truth, u.t_ns) * T_B_C).q;
    Eigen::Quaterniond e = u.T_W_C.q * q_true.conjugate();
    if (e.w() < 0) e.coeffs() = -e.coeffs();  // the same rotation, angle in (-pi, pi]
    sum += 2.0 * std::atan2(e.z(), e.w());
  }
  return r.final_updates.empty() ? 0.0 : sum / static_cast<double>(r.final_updates.size());
}

// The priors share a 2 deg yaw error (the filter's, correlated over the whole walk); the
// GNSS fixes do not. Taken as independent, the keyframes' priors hold the final map to it;
// de-weighted for their correlation in the global adjustment (the default), the anchors
// turn the map back towards the truth. Tracking and the live poses are the local
// adjustments', which the default leaves as they were.
TEST_F(VisualSlamOnRenderedSession, ASharedYawErrorOfThePriorsGivesWayToTheAnchorsInTheGlobalBa) {
  const double offset = 2.0 * kDeg;
  VisualSlamConfig independent;
  independent.pose_prior_yaw_correlation_s = 0.0;
  const RunResult before = run_slam(*session_, 0, 0, independent, offset);
  const RunResult after = run_slam(*session_, 0, 0, VisualSlamConfig{}, offset);
  ASSERT_GE(before.final_updates.size(), 4u);
  ASSERT_GE(after.final_updates.size(), 4u);
  const double yaw_before = final_keyframes_yaw(*session_, before);
  const double yaw_after = final_keyframes_yaw(*session_, after);
  std::cout << "final keyframes' mean yaw error: priors as independent " << yaw_before / kDeg
            << " deg, de-weighted " << yaw_after / kDeg << " deg (priors " << offset / kDeg << ")\n";
  EXPECT_GT(std::abs(yaw_before), 0.5 * offset);
  // 15 s of a short walk (less than the 40 s correlation time): the anchors take back a
  // part (2.25 -> 1.69 deg when written), not all of it.
  EXPECT_LT(std::abs(yaw_after), 0.85 * std::abs(yaw_before));
  // The local adjustments are untouched: the same frames are tracked.
  EXPECT_EQ(after.stats.frames_tracked, before.stats.frames_tracked);
}

}  // namespace
}  // namespace geoposed::slam
