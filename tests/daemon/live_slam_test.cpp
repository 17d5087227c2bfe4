// SLAM in the live pipeline (issues 12 and 14): a simulated session with images is fed to
// LivePipeline sample by sample, each camera frame carrying its decoded image, as the
// camera driver hands it over. SLAM's camera poses and keyframes come out on the SLAM
// thread; with a queue that drops nothing they equal the replay's causal camera rows
// (camera_live.tum); a SLAM that falls behind has its frames dropped and counted while
// the filter's output stays what it is without SLAM; stop() does not deadlock; SLAM
// feedback reaches the filter live. No sleeps: the tests wait on events, with bounds.

#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <opencv2/core/mat.hpp>
#include <variant>

#include "geoposed/core/session.hpp"
#include "geoposed/core/session_reader.hpp"
#include "geoposed/core/tum.hpp"
#include "geoposed/images/session_images.hpp"
#include "geoposed/pipeline/live.hpp"
#include "geoposed/pipeline/replay.hpp"
#include "geoposed/simulate/scenario.hpp"
#include "geoposed/simulate/simulator.hpp"
#include "temp_dir.hpp"

namespace geoposed::pipeline {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
constexpr auto kBound = 180s;  // a loaded 2-core machine; a hang fails, not a slow run

/// A condition to wait for, with a bound, set from other threads.
class Event {
 public:
  void notify() { cv_.notify_all(); }
  template <typename Pred>
  bool wait(Pred pred) {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, kBound, pred);
  }
  std::mutex& mutex() { return mutex_; }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
};

/// What the pipeline gave out: filter poses (fusion thread), camera poses given to SLAM
/// (fusion thread), SLAM's frames and keyframes (SLAM thread).
class Recorder : public PoseSink, public SlamSink {
 public:
  struct SlamRow {
    TimestampNs t_ns;
    Pose T_W_C;
    bool from_slam;
  };
  std::vector<PoseEstimate> filter;
  std::vector<SlamRow> slam_rows;
  std::map<std::uint64_t, std::vector<std::uint64_t>> revisions;  // per keyframe id
  std::uint64_t frames_to_slam = 0;  // fusion thread: every frame handed on
  std::uint64_t posed_to_slam = 0;   // of those, with the filter's camera pose
  std::uint64_t slam_frames = 0;     // SLAM thread: frames SLAM reported (the posed ones)
  Event event;

  void on_filter_pose(const PoseEstimate& body, const fusion::FilterState&) override {
    filter.push_back(body);
  }
  void on_camera_pose(const CameraFrame&, const PoseEstimate&) override { count_frame(true); }
  void on_unposed_frame(const CameraFrame&, TimestampNs) override { count_frame(false); }
  void on_gnss_fix(const GnssFix&, const std::optional<Eigen::Vector3d>&) override {}
  void on_slam_frame(const CameraFrame&, const PoseEstimate& filter_camera,
                     const std::optional<PoseEstimate>& slam_camera) override {
    {
      std::lock_guard lock(event.mutex());
      ++slam_frames;
      if (slam_camera || filter_camera.initialised) {
        const PoseEstimate& c = slam_camera ? *slam_camera : filter_camera;
        slam_rows.push_back({c.t_ns, Pose{c.q_WX, c.p_WX}, slam_camera.has_value()});
      }
    }
    event.notify();
  }
  void on_keyframe(const PoseEstimate& kf) override {
    std::lock_guard lock(event.mutex());
    revisions[kf.keyframe_id].push_back(kf.revision);
  }

 private:
  void count_frame(bool posed) {
    {
      std::lock_guard lock(event.mutex());
      ++frames_to_slam;
      posed_to_slam += posed;
    }
    event.notify();
  }
};

/// A simulated smoke walk with camera images, made once for the suite.
class LiveSlam : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir;
    simulate::SimulateOptions so;
    so.seed = 3;
    so.duration_s = 10;
    simulate::Simulator(simulate::find_scenario("smoke"), so).write(session());
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static fs::path session() { return dir_->path() / "s"; }

  /// The live pipeline's options for the session, as `geoposed run` sets them (its pose
  /// at every IMU sample aside: it does not change the estimator).
  static LiveOptions live_options(Recorder& rec, bool slam) {
    const SessionLayout layout = open_session(session());
    LiveOptions o;
    o.stage.calibration = layout.metadata.calibration;
    o.stage.origin = layout.metadata.origin;
    o.queue_capacity = 1 << 20;  // the test offers the whole session at once: none dropped
    o.sinks = {&rec};
    if (slam) {
      LiveSlamOptions so;
      so.sinks = {&rec};
      o.slam = so;
    }
    return o;
  }

  /// Offers every sample of the session in order (frames with their decoded image);
  /// `after_frame` is called after each frame was offered. Returns the samples offered.
  static std::uint64_t feed(LivePipeline& live, bool images,
                            const std::function<void()>& after_frame = {}) {
    const SessionLayout layout = open_session(session());
    SessionReader reader(layout, SessionReader::Options{.include_ground_truth = false});
    std::uint64_t n = 0;
    while (auto s = reader.next()) {
      ++n;
      if (const auto* f = std::get_if<CameraFrame>(&*s); f && images) {
        EXPECT_TRUE(live.offer(*f, std::make_shared<const cv::Mat>(load_image(*f))));
        if (after_frame) after_frame();
      } else {
        EXPECT_TRUE(live.offer(std::move(*s)));
      }
    }
    return n;
  }

  static testing::TempDir* dir_;
};
testing::TempDir* LiveSlam::dir_ = nullptr;

double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a.angularDistance(b);
}

TEST_F(LiveSlam, CameraPosesAndKeyframesComeOutAndEqualTheReplaysCausalCameraRows) {
  // The replay of the same session: its camera_live.tum holds what a live client got (each
  // frame's SLAM pose as SLAM reported it, else the filter's). Not camera.tum: that is each
  // frame re-anchored on the keyframes' poses after the end-of-replay global adjustment,
  // which a live run cannot know when it publishes (and does not run at stop).
  const fs::path out = dir_->path() / "replay";
  ReplayOptions ro;
  ro.session = session();
  ro.out = out;
  run_replay(ro);
  const std::vector<StampedPose> replay_rows = read_tum(out / "camera_live.tum");
  ASSERT_FALSE(replay_rows.empty());

  Recorder rec;
  LiveOptions o = live_options(rec, true);
  o.slam->queue_frames = 1 << 20;  // drops nothing: SLAM sees what replay's SLAM saw
  LivePipeline live(o);
  ASSERT_TRUE(live.slam_running());
  live.start();
  feed(live, true);
  live.stop();  // drains fusion, then SLAM's queue

  const LiveStats st = live.stats();
  for (std::size_t k = 0; k < kSampleKinds; ++k) EXPECT_EQ(st.dropped[k], 0u) << k;
  ASSERT_TRUE(st.slam);
  EXPECT_EQ(st.slam->frames_dropped, 0u);
  EXPECT_EQ(st.slam->inputs_dropped, 0u);
  EXPECT_GT(st.slam->keyframes, 0u);
  EXPECT_GT(st.slam->map_points, 0u);

  // SLAM tracked most frames, and keyframes came with rising revisions per id.
  std::size_t from_slam = 0;
  for (const auto& r : rec.slam_rows) from_slam += r.from_slam;
  EXPECT_GT(from_slam, 20u) << from_slam << " of " << rec.slam_rows.size();
  EXPECT_EQ(from_slam, st.slam->frames_tracked);
  ASSERT_FALSE(rec.revisions.empty());
  bool refined = false;
  for (const auto& [id, revs] : rec.revisions) {
    for (std::size_t i = 1; i < revs.size(); ++i) EXPECT_GT(revs[i], revs[i - 1]) << "keyframe " << id;
    refined = refined || revs.size() > 1;
  }
  EXPECT_TRUE(refined) << "no keyframe was re-estimated";

  // The same inputs in the same order: the same poses (to the 1e-9 of the TUM text).
  ASSERT_EQ(rec.slam_rows.size(), replay_rows.size());
  for (std::size_t i = 0; i < replay_rows.size(); ++i) {
    EXPECT_EQ(rec.slam_rows[i].t_ns, replay_rows[i].t_ns) << i;
    EXPECT_LT((rec.slam_rows[i].T_W_C.p - replay_rows[i].pose.p).norm(), 1e-8) << i;
    EXPECT_LT(angle_between(rec.slam_rows[i].T_W_C.q, replay_rows[i].pose.q), 1e-8) << i;
  }
}

TEST_F(LiveSlam, ASlowSlamHasFramesDroppedAndCountedWhileTheFilterGoesOnUnchanged) {
  // The reference: no images reach SLAM (none runs).
  Recorder reference;
  {
    LivePipeline live(live_options(reference, false));
    ASSERT_FALSE(live.slam_running());
    live.start();
    feed(live, false);
    live.stop();
  }
  ASSERT_FALSE(reference.filter.empty());

  // SLAM stuck on its first frame (the hook) until released, with a 2-frame queue and its
  // feedback on: if fusion waited for SLAM, or took anything from it, this run would hang
  // or differ.
  Recorder rec;
  LiveOptions o = live_options(rec, true);
  o.slam->queue_frames = 2;
  o.slam->feedback.enabled = true;
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  o.slam->before_input = [released](const SlamInput& in) {
    if (std::holds_alternative<SlamFrameInput>(in)) released.wait();
  };
  std::vector<std::string> warnings;
  std::mutex warnings_mutex;
  o.slam->warn = [&](const std::string& w) {
    std::lock_guard lock(warnings_mutex);
    warnings.push_back(w);
  };
  Event progressed;
  std::uint64_t processed = 0;
  o.on_progress = [&] {
    {
      std::lock_guard lock(progressed.mutex());
      ++processed;
    }
    progressed.notify();
  };
  o.idle_progress = 3600s;  // on_progress counts samples only
  auto live = std::make_unique<LivePipeline>(o);
  // Released whatever happens (a failed assertion returns early: SLAM must not stay stuck
  // while the pipeline is destroyed).
  bool was_released = false;
  const auto free_slam = [&] {
    if (!was_released) release.set_value();
    was_released = true;
  };
  struct Guard {
    std::function<void()> f;
    ~Guard() { f(); }
  } guard{free_slam};
  live->start();
  const std::uint64_t offered = feed(*live, true);
  // Every sample went through fusion while SLAM was stuck.
  ASSERT_TRUE(progressed.wait([&] { return processed == offered; }))
      << processed << " of " << offered << " samples fused";

  const LiveStats st = live->stats();
  ASSERT_TRUE(st.slam);
  const std::uint64_t to_slam = rec.frames_to_slam;
  ASSERT_GT(to_slam, 10u);
  // One frame held by the hook, at most two queued: the rest dropped.
  EXPECT_GE(st.slam->frames_dropped, to_slam - 3);
  EXPECT_LE(st.slam->frames_dropped, to_slam - 1);
  EXPECT_EQ(st.slam->frames, 0u);  // none processed yet
  for (std::size_t k = 0; k < kSampleKinds; ++k) EXPECT_EQ(st.dropped[k], 0u) << k;
  {
    std::lock_guard lock(warnings_mutex);
    ASSERT_FALSE(warnings.empty());
    EXPECT_NE(warnings.front().find("SLAM is behind: 1 camera frame dropped"), std::string::npos)
        << warnings.front();
    // Rate-limited: at most one line per 10 s of frame time (a 10 s session: one or two).
    EXPECT_LE(warnings.size(), 2u);
  }

  const auto fc = live->feedback_counters();
  ASSERT_TRUE(fc);
  EXPECT_EQ(fc->measurements, 0u);

  // Released, SLAM processes the frames it holds; stop() returns (no deadlock).
  free_slam();
  auto stopped = std::async(std::launch::async, [&] { live->stop(); });
  ASSERT_EQ(stopped.wait_for(kBound), std::future_status::ready) << "stop() hangs";
  const LiveStats end = live->stats();
  EXPECT_EQ(end.slam->frames_dropped, st.slam->frames_dropped);
  EXPECT_LE(rec.slam_frames, 3u);  // the held and the queued ones (if they had a prior)

  // The filter's poses (with the last epoch's, completed by stop()) are the reference's,
  // bit for bit.
  ASSERT_EQ(rec.filter.size(), reference.filter.size());
  for (std::size_t i = 0; i < rec.filter.size(); ++i) {
    ASSERT_EQ(rec.filter[i].t_ns, reference.filter[i].t_ns) << i;
    ASSERT_EQ(rec.filter[i].p_WX, reference.filter[i].p_WX) << i;
    ASSERT_EQ(rec.filter[i].q_WX.coeffs(), reference.filter[i].q_WX.coeffs()) << i;
  }
  EXPECT_EQ(live->feedback_counters()->measurements, 0u);
}

TEST_F(LiveSlam, FeedbackReachesTheFilterLiveWhenSlamKeepsUp) {
  // Each frame is offered once SLAM has finished the frames before it (waited for, with a
  // bound), so every SLAM result is there in time: none late, some applied.
  Recorder rec;
  LiveOptions o = live_options(rec, true);
  o.slam->feedback.enabled = true;
  LivePipeline live(o);
  live.start();
  std::uint64_t frames = 0;
  feed(live, true, [&] {
    ++frames;
    // Fused, and SLAM reported every frame that had the filter's pose (it skips others).
    ASSERT_TRUE(rec.event.wait([&] {
      return rec.frames_to_slam == frames && rec.slam_frames == rec.posed_to_slam;
    })) << "frame " << frames;
  });
  live.stop();
  const auto fc = live.feedback_counters();
  ASSERT_TRUE(fc);
  EXPECT_GT(fc->measurements, 0u);
  EXPECT_EQ(fc->late, 0u);
  EXPECT_EQ(live.stats().slam->frames_dropped, 0u);
}

}  // namespace
}  // namespace geoposed::pipeline
