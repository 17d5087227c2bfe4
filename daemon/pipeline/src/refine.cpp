#include "geoposed/pipeline/refine.hpp"

#include <fmt/format.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core/mat.hpp>
#include <variant>

#include "geoposed/images/session_images.hpp"
#include "geoposed/core/session.hpp"
#include "geoposed/core/session_reader.hpp"
#include "geoposed/core/tum.hpp"
#include "geoposed/pipeline/fusion_stage.hpp"
#include "geoposed/pipeline/point_cloud_ply.hpp"
#include "geoposed/slam/refiner.hpp"

namespace geoposed::pipeline {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

constexpr std::uint64_t kSkipsReported = 5;

/// The filter's outputs the refiner needs: each posed frame and each fix with a position.
class PriorCollector : public PoseSink {
 public:
  struct PosedFrame {
    CameraFrame frame;
    PoseEstimate camera;
  };
  std::vector<PosedFrame> frames;
  std::vector<slam::SlamGnssFix> fixes;
  std::size_t unposed_frames = 0;

  void on_filter_pose(const PoseEstimate&, const fusion::FilterState&) override {}
  void on_camera_pose(const CameraFrame& frame, const PoseEstimate& camera) override {
    frames.push_back(PosedFrame{frame, camera});
  }
  void on_gnss_fix(const GnssFix& fix, const std::optional<Eigen::Vector3d>& p_W) override {
    if (!p_W) return;
    fixes.push_back(slam::SlamGnssFix::with_covariance_or_default(fix.t_ns, *p_W, fix.cov_enu));
  }
  void on_unposed_frame(const CameraFrame&, TimestampNs) override { ++unposed_frames; }
};

void write_covariance(const std::filesystem::path& file,
                      const std::vector<slam::RefinedFrame>& frames) {
  std::ofstream out(file, std::ios::binary);
  out << "#timestamp [ns],upper triangle of the 6x6 covariance of the camera pose T_W_C, "
         "row-major, order [dp (W, m), dtheta (C, rad)] (q_true = q Exp(dtheta))\n";
  for (const slam::RefinedFrame& f : frames) {
    if (!f.covariance) continue;
    std::string line = std::to_string(f.t_ns);
    for (int r = 0; r < 6; ++r)
      for (int c = r; c < 6; ++c) line += fmt::format(",{:.9e}", (*f.covariance)(r, c));
    out << line << '\n';
  }
  out.close();
  if (!out) throw InputError(file, "write failed");
}

}  // namespace

RefineSummary run_refine(const RefineOptions& options) {
  const auto wall_start = Clock::now();
  const auto progress = [&](const std::string& step, std::size_t done, std::size_t total) {
    if (options.progress) options.progress(step, done, total);
  };
  SessionLayout layout = open_session(options.session);
  if (options.warn)
    for (const std::string& note : layout.notes) options.warn(note);
  const std::filesystem::path yaml = layout.root / "session.yaml";
  if (!layout.has(StreamId::kCam0))
    throw InputError(layout.root, "no cam0 stream: refine adjusts camera frames, the session has none");
  if (!layout.metadata.calibration.cam0)
    throw InputError(yaml, "cam0: no camera calibration: refine needs the intrinsics");
  if (!layout.has(StreamId::kGnss0))
    throw InputError(layout.root,
                     "no gnss0 stream: refine anchors the adjustment to GNSS and takes its "
                     "priors from the GNSS-initialised filter (a vision-only refinement is "
                     "not implemented)");
  const CameraCalibration camera = *layout.metadata.calibration.cam0;
  const Eigen::Vector3d p_imu_antenna = layout.metadata.calibration.gnss0
                                            ? layout.metadata.calibration.gnss0->p_imu_antenna
                                            : Eigen::Vector3d::Zero();

  // 1. The filter, as replay runs it.
  progress("filter", 0, 0);
  const auto t_filter = Clock::now();
  FusionStageConfig config;
  config.calibration = layout.metadata.calibration;
  config.origin = layout.metadata.origin;
  PriorCollector priors;
  FusionStage stage(config, priors);
  std::size_t frames_in_session = 0;
  {
    SessionReader reader(layout, SessionReader::Options{.include_ground_truth = false});
    while (const std::optional<Sample> s = reader.next()) {
      if (std::holds_alternative<CameraFrame>(*s)) ++frames_in_session;
      stage.process(*s);
    }
    stage.finish();
  }
  const double filter_s = seconds_since(t_filter);
  if (frames_in_session == 0)
    throw InputError(layout.data_file(StreamId::kCam0), "no camera frames: nothing to refine");
  if (priors.frames.empty())
    throw InputError(layout.data_file(StreamId::kGnss0),
                     "the filter never initialised (no usable GNSS fix), so no frame has a "
                     "prior: nothing to refine");
  if (!stage.origin()) throw InputError(layout.root, "no world origin (no session origin, no fix)");

  // 2. Every posed frame's image through the refiner.
  std::filesystem::create_directories(options.out);
  slam::RefinerConfig rc;
  rc.covariance_stride = options.covariance_stride;
  slam::Refiner refiner(camera, p_imu_antenna, rc);
  for (const slam::SlamGnssFix& f : priors.fixes) refiner.add_gnss(f);
  std::map<std::string, std::uint64_t> skipped;
  double image_load_s = 0;
  const std::size_t total = priors.frames.size();
  for (std::size_t k = 0; k < total; ++k) {
    const PriorCollector::PosedFrame& pf = priors.frames[k];
    const auto t0 = Clock::now();
    cv::Mat image;
    const auto skip = [&](const std::string& reason, const std::string& detail) {
      const std::uint64_t n = ++skipped[reason];
      if (options.warn && n <= kSkipsReported)
        options.warn(fmt::format("image of frame {} skipped ({}): {}{}", pf.frame.sequence, reason,
                                 detail, n == kSkipsReported ? "; further ones are counted" : ""));
    };
    std::error_code ec;
    if (!std::filesystem::is_regular_file(pf.frame.image_path, ec)) {
      skip("missing", pf.frame.image_path.string() + ": no such file");
    } else {
      try {
        image = load_image(pf.frame);
        if (image.cols != camera.width || image.rows != camera.height) {
          skip("wrong_size", fmt::format("{}: {}x{}, cam0 is {}x{}", pf.frame.image_path.string(),
                                         image.cols, image.rows, camera.width, camera.height));
          image = cv::Mat();
        }
      } catch (const std::exception& e) {
        skip("unreadable", e.what());
        image = cv::Mat();
      }
    }
    image_load_s += seconds_since(t0);
    refiner.add_frame(slam::RefineFrameInput{.t_ns = pf.camera.t_ns,
                                             .sequence = pf.frame.sequence,
                                             .image = image,
                                             .prior = pf.camera});
    progress("tracking", k + 1, total);
  }
  const slam::RefineResult result =
      refiner.solve([&](const std::string& step) { progress(step, 0, 0); });
  const slam::RefineStats& st = result.stats;
  if (result.frames.empty())
    throw InputError(layout.data_file(StreamId::kCam0),
                     fmt::format("no frame could be registered ({} frames, {} usable, {} tracks "
                                 "triangulated)",
                                 st.frames, st.frames_usable, st.tracks_triangulated));

  // 3. The files.
  std::vector<StampedPose> poses;
  poses.reserve(result.frames.size());
  for (const slam::RefinedFrame& f : result.frames) poses.push_back(StampedPose{f.t_ns, f.T_W_C});
  write_tum(options.out / "reference.tum", poses,
            "geoposed refine: camera T_W_C per registered frame, bundle-adjusted (W = ENU at "
            "the origin)");
  write_point_cloud_ply(options.out / "points.ply", result.points,
                        "geoposed refine: adjusted points p_W (W = ENU at the origin, m)");
  write_covariance(options.out / "covariance.csv", result.frames);

  const double wall_s = seconds_since(wall_start);
  const Geodetic& o = *stage.origin();
  nlohmann::ordered_json j;
  j["session"] = layout.root.string();
  j["origin"] = {{"latitude_deg", o.latitude_deg}, {"longitude_deg", o.longitude_deg},
                 {"height_m", o.height_m}};
  j["origin_source"] = to_string(stage.origin_source());
  j["frames_in_session"] = frames_in_session;
  j["frames_with_prior"] = total;
  j["frames_usable"] = st.frames_usable;
  j["frames_registered"] = st.frames_registered;
  j["frames_total"] = frames_in_session;
  nlohmann::ordered_json images = nlohmann::ordered_json::object();
  for (const auto& [reason, n] : skipped) images[reason] = n;
  j["images_skipped"] = images;
  j["registration_rejected"] = {{"too_few_inliers", st.registration_rejected_inliers},
                                {"gate", st.registration_rejected_gate}};
  j["tracks"] = st.tracks;
  j["tracks_triangulated"] = st.tracks_triangulated;
  j["tracks_short"] = st.tracks_short;
  nlohmann::ordered_json rejected = nlohmann::ordered_json::object();
  for (const auto& [why, n] : st.tracks_rejected) rejected[why] = n;
  j["tracks_rejected"] = rejected;
  j["points"] = st.points;
  j["observations"] = st.observations;
  j["inliers"] = st.observations - st.observation_outliers;
  j["outliers"] = st.observation_outliers;
  j["reprojection_rms_px"] = st.reprojection_rms_px;
  j["reprojection_rms_px_all"] = st.reprojection_rms_px_all;
  j["gnss"] = {{"fixes", st.gnss_fixes},
               {"anchors", st.gnss_anchors},
               {"residual_rms_m", {{"horizontal", st.gnss_residual_rms_h_m},
                                   {"vertical", st.gnss_residual_rms_v_m}}},
               {"white_residual_rms_m", {{"horizontal", st.gnss_white_residual_rms_h_m},
                                         {"vertical", st.gnss_white_residual_rms_v_m}}},
               {"prior_residual_rms_m", {{"horizontal", st.gnss_prior_residual_rms_h_m},
                                         {"vertical", st.gnss_prior_residual_rms_v_m}}}};
  j["loops"] = {{"frames_with_descriptors", st.loop_frames},
                {"candidates_tried", st.loop_candidates_tried},
                {"verified", st.loop_verified},
                {"tracks_merged", st.loop_tracks_merged}};
  j["priors"] = {{"pose", st.pose_priors}, {"relative", st.relative_priors}};
  j["bundle_adjustment"] = {{"converged", st.ba.converged},
                            {"iterations", st.ba.iterations},
                            {"initial_cost", st.ba.initial_cost},
                            {"final_cost", st.ba.final_cost}};
  j["covariance"] = {{"frames", st.covariance_frames},
                     {"stride", options.covariance_stride},
                     {"error", st.covariance_error}};
  j["wall_time_s"] = wall_s;
  j["timings_s"] = {{"filter", filter_s},
                    {"image_load", image_load_s},
                    {"tracking", st.timings.tracking_s},
                    {"triangulation", st.timings.triangulation_s},
                    {"loops", st.timings.loops_s},
                    {"registration", st.timings.registration_s},
                    {"bundle_adjustment_and_covariance", st.timings.ba_s}};
  {
    const std::filesystem::path file = options.out / "refine.json";
    std::ofstream out(file, std::ios::binary);
    out << j.dump(2) << '\n';
    out.close();
    if (!out) throw InputError(file, "write failed");
  }
  return RefineSummary{.frames = frames_in_session,
                       .frames_registered = st.frames_registered,
                       .points = st.points,
                       .reprojection_rms_px = st.reprojection_rms_px,
                       .wall_time_s = wall_s};
}

}  // namespace geoposed::pipeline
