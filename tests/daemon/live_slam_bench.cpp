// Benchmark program (figures for docs/BENCHMARKS.md, "Live SLAM thread"; not run by ctest):
// what the live SLAM thread keeps up with. A session with images is offered to
// LivePipeline sample by sample, paced at --speed times real time as drivers would hand
// them over (each frame with its decoded image, loaded before its due time so that image
// decoding is not counted), with SLAM on its own thread behind its dropping queue. Prints
// JSON: frames handed to SLAM, processed, dropped, tracked, keyframes, and the SLAM
// thread's time per processed frame (mean, p50, p99, max: from the input's pop to its
// result, keyframe bundle adjustments included).
//
//   live_slam_bench SESSION [--speed F] [--queue-frames N]

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <iostream>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/core/mat.hpp>
#include <thread>
#include <variant>

#include "geoposed/core/session.hpp"
#include "geoposed/core/session_reader.hpp"
#include "geoposed/images/session_images.hpp"
#include "geoposed/pipeline/live.hpp"

namespace {

using namespace geoposed;
using namespace geoposed::pipeline;
using Clock = std::chrono::steady_clock;

/// Times each processed frame on the SLAM thread: from before_input to on_slam_frame.
class FrameTimer : public SlamSink {
 public:
  void started() { t0_ = Clock::now(); }
  void on_slam_frame(const CameraFrame&, const PoseEstimate&,
                     const std::optional<PoseEstimate>& slam_camera) override {
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0_).count();
    std::lock_guard lock(mutex_);
    ms_.push_back(ms);
    tracked_ += slam_camera.has_value();
  }
  void on_keyframe(const PoseEstimate&) override {}
  nlohmann::json summary() const {
    std::lock_guard lock(mutex_);
    std::vector<double> v = ms_;
    std::sort(v.begin(), v.end());
    const auto q = [&](double p) {
      return v.empty() ? 0.0 : v[std::min(v.size() - 1, static_cast<std::size_t>(p * v.size()))];
    };
    double sum = 0;
    for (double x : v) sum += x;
    return {{"frames_timed", v.size()},
            {"tracked", tracked_},
            {"mean_ms", v.empty() ? 0.0 : sum / v.size()},
            {"p50_ms", q(0.5)},
            {"p99_ms", q(0.99)},
            {"max_ms", v.empty() ? 0.0 : v.back()}};
  }

 private:
  Clock::time_point t0_;  // SLAM thread only
  mutable std::mutex mutex_;
  std::vector<double> ms_;
  std::uint64_t tracked_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("live SLAM thread: frames processed vs dropped at a pace");
  std::string session;
  double speed = 1.0;
  std::size_t queue_frames = LiveSlamOptions{}.queue_frames;
  app.add_option("SESSION", session, "Session directory (with cam0 images)")->required();
  app.add_option("--speed", speed, "Pace: F times real time")->check(CLI::PositiveNumber);
  app.add_option("--queue-frames", queue_frames, "SLAM's live queue (frames)");
  CLI11_PARSE(app, argc, argv);

  const SessionLayout layout = open_session(session);
  FrameTimer timer;
  LiveOptions o;
  o.stage.calibration = layout.metadata.calibration;
  o.stage.origin = layout.metadata.origin;
  o.stage.pose_at_imu = true;  // as geoposed run
  LiveSlamOptions so;
  so.queue_frames = queue_frames;
  so.vision_only_start = !layout.has(StreamId::kGnss0);
  so.sinks = {&timer};
  so.before_input = [&](const SlamInput& in) {
    if (std::holds_alternative<SlamFrameInput>(in)) timer.started();
  };
  std::uint64_t warnings = 0;
  so.warn = [&](const std::string&) { ++warnings; };
  o.slam = so;
  LivePipeline live(o);
  if (!live.slam_running()) {
    std::cerr << "live_slam_bench: SLAM does not run on " << session << " (no cam0?)\n";
    return 1;
  }
  live.start();

  SessionReader reader(layout, SessionReader::Options{.include_ground_truth = false});
  std::optional<TimestampNs> first;
  const auto wall0 = Clock::now();
  std::uint64_t frames = 0;
  while (auto s = reader.next()) {
    const TimestampNs t = timestamp_of(*s);
    if (!first) first = t;
    FrameImagePtr image;
    if (const auto* f = std::get_if<CameraFrame>(&*s))
      image = std::make_shared<const cv::Mat>(load_image(*f));  // before its due time
    std::this_thread::sleep_until(
        wall0 + std::chrono::duration_cast<Clock::duration>(
                    std::chrono::duration<double>(to_seconds(t - *first) / speed)));
    if (const auto* f = std::get_if<CameraFrame>(&*s)) {
      ++frames;
      live.offer(*f, std::move(image));
    } else {
      live.offer(std::move(*s));
    }
  }
  const double wall_s = std::chrono::duration<double>(Clock::now() - wall0).count();
  live.stop();
  const LiveStats st = live.stats();
  nlohmann::json j;
  j["session"] = session;
  j["speed"] = speed;
  j["queue_frames"] = queue_frames;
  j["wall_s"] = wall_s;
  j["frames_offered"] = frames;
  j["slam_frames_processed"] = st.slam->frames;
  j["slam_frames_tracked"] = st.slam->frames_tracked;
  j["slam_frames_dropped"] = st.slam->frames_dropped;
  j["slam_inputs_dropped"] = st.slam->inputs_dropped;
  j["slam_keyframes"] = st.slam->keyframes;
  j["drop_log_lines"] = warnings;
  j["per_frame"] = timer.summary();
  std::cout << j.dump(2) << '\n';
  return 0;
}
