#include "geoposed/pipeline/slam_stage.hpp"

#include <fmt/format.h>

#include <chrono>
#include <filesystem>
#include <stdexcept>

#include "geoposed/core/error.hpp"
#include "geoposed/images/session_images.hpp"
#include "geoposed/slam/imu_attitude.hpp"
#include "geoposed/slam/visual_slam.hpp"

namespace geoposed::pipeline {
namespace {

using Clock = std::chrono::steady_clock;
/// Skipped images named one by one per reason (all are counted).
constexpr std::uint64_t kSkipsReported = 10;

slam::VisualSlamConfig slam_config(bool vision_only_start) {
  slam::VisualSlamConfig c;
  c.vision_only_start = vision_only_start;
  return c;
}

const CameraCalibration& usable_camera(const SessionCalibration& c) {
  if (!c.cam0) throw std::invalid_argument("SLAM needs a cam0 calibration; the session has none");
  return *c.cam0;
}

}  // namespace

struct SlamStage::Impl {
  Impl(const SessionCalibration& calibration, SlamSink& s,
       std::function<void(const std::string&)> w, bool vision_only_start)
      : camera(usable_camera(calibration)),
        slam(camera, calibration.gnss0 ? calibration.gnss0->p_imu_antenna : Eigen::Vector3d::Zero(),
             slam_config(vision_only_start)),
        sink(s),
        warn(std::move(w)),
        vision_only_start(vision_only_start),
        q_B_C(Eigen::Quaterniond(camera.T_cam_imu.rotation()).conjugate().normalized()) {}

  CameraCalibration camera;
  slam::VisualSlam slam;
  SlamSink& sink;
  std::function<void(const std::string&)> warn;
  bool vision_only_start;
  slam::ImuAttitude attitude;  ///< the IMU's own attitude, for frames without a filter pose
  SlamStageStats stats;
  Eigen::Quaterniond q_B_C;

  void skip(const CameraFrame& frame, const std::string& reason, const std::string& detail) {
    const std::uint64_t n = ++stats.images_skipped[reason];
    if (warn && n <= kSkipsReported)
      warn(fmt::format("image of frame {} skipped ({}): {}{}", frame.sequence, reason, detail,
                       n == kSkipsReported ? "; further ones are counted, not reported" : ""));
  }

  cv::Mat load(const SlamFrameInput& in) {
    const CameraFrame& frame = in.frame;
    const auto t0 = Clock::now();
    cv::Mat image;
    std::string named;  // how a skip names the image: its file, or nothing (in memory)
    std::error_code ec;
    if (in.image) {  // in memory (live): shares the pixels (SLAM only reads them)
      if (in.image->empty())
        skip(frame, "unreadable", "an empty image");
      else
        image = *in.image;
    } else if (!std::filesystem::is_regular_file(frame.image_path, ec)) {
      skip(frame, "missing", frame.image_path.string() + ": no such file");
    } else {
      named = frame.image_path.string() + ": ";
      try {
        image = load_image(frame);
      } catch (const std::exception& e) {  // InputError naming the file; never a crash
        skip(frame, "unreadable", e.what());
        image = cv::Mat();
      }
    }
    if (!image.empty() && (image.cols != camera.width || image.rows != camera.height)) {
      skip(frame, "wrong_size",
           fmt::format("{}{}x{}, cam0 is {}x{}", named, image.cols, image.rows, camera.width,
                       camera.height));
      image = cv::Mat();
    }
    stats.timings.image_load_s += std::chrono::duration<double>(Clock::now() - t0).count();
    return image;
  }

  void publish(const std::vector<slam::KeyframeUpdate>& updates) {
    for (const slam::KeyframeUpdate& u : updates) {
      PoseEstimate kf;
      kf.t_ns = u.t_ns;
      kf.frame = PoseFrame::kCamera;
      kf.source = PoseSource::kKeyframe;
      kf.p_WX = u.T_W_C.p;
      kf.q_WX = u.T_W_C.q;
      kf.keyframe_id = u.keyframe_id;
      kf.revision = u.revision;
      kf.initialised = true;
      sink.on_keyframe(kf);
    }
  }

  void on_frame(const SlamFrameInput& in) {
    if (!in.camera.initialised && !vision_only_start) {
      // No prior and no vision-only start (a session with GNSS): SLAM waits for the filter,
      // as if the frame had not come (its tracker state unchanged).
      ++stats.frames_without_prior;
      return;
    }
    ++stats.frames;
    slam::SlamFrame f;
    f.t_ns = in.camera.t_ns;
    f.sequence = in.frame.sequence;
    f.image = load(in);
    if (in.camera.initialised) {
      f.prior = in.camera;
    } else {
      ++stats.frames_without_prior;
      if (const auto q_G_B = attitude.attitude_at(f.t_ns)) f.q_G_C = (*q_G_B * q_B_C).normalized();
    }
    const slam::SlamFrameResult r = slam.process(f);
    if (r.camera)
      ++stats.frames_tracked;
    else
      ++stats.frames_filter;
    sink.on_slam_frame(in.frame, in.camera, r.camera);
    publish(r.keyframes);
  }

  void on_gnss(const SlamGnssInput& in) {
    ++stats.gnss_fixes;
    slam.add_gnss(slam::SlamGnssFix::with_covariance_or_default(in.t_ns, in.p_W_antenna, in.cov_W));
  }
};

SlamStage::SlamStage(const SessionCalibration& calibration, SlamSink& sink,
                     std::function<void(const std::string&)> warn, bool vision_only_start)
    : impl_(std::make_unique<Impl>(calibration, sink, std::move(warn), vision_only_start)) {}

SlamStage::~SlamStage() = default;

void SlamStage::process(const SlamInput& input) {
  if (const auto* f = std::get_if<SlamFrameInput>(&input))
    impl_->on_frame(*f);
  else if (const auto* imu = std::get_if<SlamImuInput>(&input))
    impl_->attitude.add(*imu);
  else
    impl_->on_gnss(std::get<SlamGnssInput>(input));
}

void SlamStage::finish() { impl_->publish(impl_->slam.finish()); }

SlamStageStats SlamStage::stats() const {
  SlamStageStats s = impl_->stats;
  const slam::SlamStats& v = impl_->slam.stats();
  s.keyframes = v.keyframes;
  s.map_points = impl_->slam.all_points().size();
  s.maps = v.maps;
  s.tracking_losses = v.tracking_losses;
  s.recoveries = v.recoveries;
  s.map_resets = v.map_resets;
  s.gate_rejections = v.gate_rejections;
  s.loop_candidates_tried = v.loop_candidates_tried;
  s.loop_verified = v.loop_verified;
  s.loop_closures = v.loop_closures;
  s.timings.loop_closure_s = v.timings.loop_closure_s;

  s.frames_vision_only = v.frames_vision_only;
  s.frames_rotation_only = v.frames_rotation_only;
  s.vision_only_maps = v.vision_only_maps;
  s.timings.front_end_s = v.timings.front_end_s;
  s.timings.tracking_s = v.timings.tracking_s;
  s.timings.local_ba_s = v.timings.local_ba_s;
  s.timings.global_ba_s = v.timings.global_ba_s;
  return s;
}

SlamStageStatus SlamStage::status() const {
  SlamStageStatus s;
  switch (impl_->slam.state()) {
    case slam::TrackingState::kTracking:
      s.state = "tracking";
      break;
    case slam::TrackingState::kLost:
      s.state = "lost";
      break;
    default:
      s.state = "initialising";
  }
  const slam::SlamStats& v = impl_->slam.stats();
  s.frames = impl_->stats.frames;
  s.frames_tracked = impl_->stats.frames_tracked;
  s.keyframes = v.keyframes;
  s.map_points = impl_->slam.map().points().size();
  s.maps = v.maps;
  s.tracking_losses = v.tracking_losses;
  for (const auto& [reason, n] : impl_->stats.images_skipped) s.images_skipped += n;
  return s;
}

std::vector<StampedPose> SlamStage::keyframes() const {
  std::vector<StampedPose> out;
  for (const slam::KeyframeUpdate& u : impl_->slam.all_keyframes())
    out.push_back(StampedPose{u.t_ns, u.T_W_C});
  return out;
}

std::vector<Eigen::Vector3d> SlamStage::map_points() const { return impl_->slam.all_points(); }

}  // namespace geoposed::pipeline
