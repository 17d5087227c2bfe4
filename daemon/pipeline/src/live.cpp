#include "geoposed/pipeline/live.hpp"

#include <fmt/format.h>

#include <atomic>
#include <stdexcept>

#include "slam_links.hpp"

namespace geoposed::pipeline {
namespace {

LivePipeline::Kind kind_of(const Sample& s) {
  if (std::holds_alternative<MagSample>(s)) return LivePipeline::kMag;
  if (std::holds_alternative<NmeaSentence>(s)) return LivePipeline::kNmea;
  if (std::holds_alternative<PpsEdge>(s)) return LivePipeline::kPps;
  if (std::holds_alternative<CameraFrame>(s)) return LivePipeline::kCamera;
  return LivePipeline::kImu;
}

/// Dropped frames are logged at most once per this much frame time (all are counted).
constexpr DurationNs kDropLogPeriodNs = 10'000'000'000;

}  // namespace

/// SLAM's side of the live pipeline: its stage, queue, thread, feedback and counters.
/// deliver() runs on the fusion thread (through `feed`), run() on the SLAM thread.
struct LivePipeline::Slam {
  Slam(LiveSlamOptions o, const SessionCalibration& calibration)
      : options(std::move(o)),
        stage(std::make_unique<SlamStage>(calibration, fanout, options.warn,
                                          options.vision_only_start)),
        queue(std::max<std::size_t>(options.queue_frames, 1) + options.queue_inputs),
        feed([this](SlamInput in) { deliver(std::move(in)); }) {
    fanout.sinks = options.sinks;
    if (options.feedback.enabled) {
      // Live: SLAM's result is applied once it is there; one not there by t_k + D is
      // dropped (counted), never waited for.
      feedback.emplace(options.feedback.delay_ns, FeedbackSchedule::Policy::kDropLate);
      const Pose T_B_C = calibration.cam0
                             ? Pose::from_isometry(calibration.cam0->T_cam_imu.inverse())
                             : Pose{};
      poster.emplace(*feedback, options.feedback, T_B_C);
      fanout.sinks.push_back(&*poster);
    }
    status = stage->status();
  }

  LiveSlamOptions options;
  SlamFanout fanout;
  std::unique_ptr<SlamStage> stage;
  std::optional<FeedbackSchedule> feedback;
  std::optional<FeedbackPoster> poster;
  BoundedQueue<SlamInput> queue;
  SlamFeed feed;
  std::atomic<std::size_t> frames_queued{0};  // frames in `queue`
  std::thread thread;

  mutable std::mutex status_mutex;  // guards what follows
  SlamStageStatus status;           // the stage's, after its last input (SLAM thread)
  std::uint64_t frames_dropped = 0, inputs_dropped = 0;  // fusion thread
  std::optional<TimestampNs> last_drop_log;
  std::uint64_t drops_since_log = 0;

  void warn(const std::string& message) const {
    if (options.warn) options.warn(message);
  }

  /// The fusion thread: hands an input to SLAM, or drops it (never waits).
  void deliver(SlamInput in) {
    if (const auto* f = std::get_if<SlamFrameInput>(&in)) {
      const TimestampNs t = f->camera.t_ns;
      const bool expected = feedback && f->camera.initialised;
      bool queued = false;
      if (frames_queued.load() < std::max<std::size_t>(options.queue_frames, 1)) {
        if (expected) feedback->expect(t);  // before SLAM can post it
        ++frames_queued;                    // before SLAM can pop it
        queued = queue.try_push(std::move(in));
        if (!queued) {
          --frames_queued;
          if (expected) feedback->withdraw(t);
        }
      }
      if (!queued) frame_dropped(t);
    } else if (!queue.try_push(std::move(in))) {
      std::lock_guard lock(status_mutex);
      ++inputs_dropped;
    }
  }

  void frame_dropped(TimestampNs t) {
    std::uint64_t total = 0, since = 0;
    {
      std::lock_guard lock(status_mutex);
      total = ++frames_dropped;
      since = ++drops_since_log;
      if (last_drop_log && t - *last_drop_log < kDropLogPeriodNs) return;
      last_drop_log = t;
      drops_since_log = 0;
    }
    warn(fmt::format(
        "SLAM is behind: {} camera frame{} dropped (not given to SLAM; {} in all); the filter "
        "goes on{}",
        since, since == 1 ? "" : "s", total,
        total == 1 ? fmt::format("; reported at most every {} s", to_seconds(kDropLogPeriodNs))
                   : ""));
  }

  /// The SLAM thread: until the queue is closed and drained, or SLAM fails.
  void run() {
    try {
      while (auto in = queue.pop()) {
        if (std::holds_alternative<SlamFrameInput>(*in)) --frames_queued;
        if (options.before_input) options.before_input(*in);
        stage->process(*in);
        const SlamStageStatus st = stage->status();
        std::lock_guard lock(status_mutex);
        status = st;
      }
    } catch (const std::exception& e) {
      failed(e.what());
    } catch (...) {
      failed("an unknown error");
    }
  }

  void failed(const std::string& why) {
    queue.close();                     // further inputs are dropped and counted
    if (feedback) feedback->close();   // nothing more will be posted
    {
      std::lock_guard lock(status_mutex);
      status.state = "failed";
    }
    warn("SLAM stopped: " + why + "; the filter goes on without it");
  }

  SlamStageStatus snapshot() const {
    std::lock_guard lock(status_mutex);
    SlamStageStatus s = status;
    s.frames_dropped = frames_dropped;
    s.inputs_dropped = inputs_dropped;
    return s;
  }
};

namespace {

std::unique_ptr<LivePipeline::Slam> make_slam(const LiveOptions& o) {
  if (!o.slam) return nullptr;
  try {
    return std::make_unique<LivePipeline::Slam>(*o.slam, o.stage.calibration);
  } catch (const std::invalid_argument& e) {  // no usable cam0: said why
    if (o.slam->warn) o.slam->warn(std::string("SLAM not run: ") + e.what() + "; fusion only");
    return nullptr;
  }
}

std::vector<PoseSink*> sinks_of(const LiveOptions& o, LivePipeline::Slam* slam) {
  std::vector<PoseSink*> sinks = o.sinks;  // the publishers first (latency), then SLAM's feed
  if (slam) sinks.push_back(&slam->feed);
  return sinks;
}

}  // namespace

LivePipeline::LivePipeline(LiveOptions options)
    : options_(std::move(options)),
      slam_(make_slam(options_)),
      fanout_(sinks_of(options_, slam_.get())),
      queue_(options_.queue_capacity),
      stage_(options_.stage, fanout_) {}

LivePipeline::~LivePipeline() { stop(); }

void LivePipeline::start() {
  if (slam_) slam_->thread = std::thread([s = slam_.get()] { s->run(); });
  thread_ = std::thread([this] { run(); });
}

bool LivePipeline::push(Item item) {
  const Kind k = kind_of(item.sample);
  const bool queued = queue_.try_push(std::move(item));
  std::lock_guard lock(counters_mutex_);
  ++offered_[k];
  if (!queued) ++dropped_[k];
  return queued;
}

bool LivePipeline::offer(Sample sample) { return push(Item{std::move(sample), nullptr}); }

bool LivePipeline::offer(CameraFrame frame, FrameImagePtr image) {
  // Without SLAM nothing uses the image: it is not held in the queue.
  return push(Item{std::move(frame), slam_ ? std::move(image) : nullptr});
}

void LivePipeline::run() {
  std::vector<fusion::PoseMeasurement> due;
  for (;;) {
    bool timed_out = false;
    std::optional<Item> item = queue_.pop_for(options_.idle_progress, timed_out);
    if (item) {
      std::lock_guard lock(mutex_);
      if (slam_ && slam_->feedback) {  // what SLAM has posted (never waits for it)
        due.clear();
        slam_->feedback->take_due(timestamp_of(item->sample), due);
        for (const fusion::PoseMeasurement& m : due) stage_.add_pose(m);
      }
      if (slam_) slam_->feed.image = std::move(item->image);
      stage_.process(item->sample);
      if (slam_) slam_->feed.image.reset();
    } else if (!timed_out) {
      break;  // closed and drained
    }
    if (options_.on_progress) options_.on_progress();
  }
  std::lock_guard lock(mutex_);
  stage_.finish();
}

void LivePipeline::stop() {
  if (stopped_) return;
  stopped_ = true;
  queue_.close();
  if (thread_.joinable()) thread_.join();
  if (slam_) {
    if (slam_->feedback) slam_->feedback->finish();
    slam_->queue.close();  // SLAM processes the few frames still queued
    if (slam_->thread.joinable()) slam_->thread.join();
  }
}

LiveStats LivePipeline::stats() const {
  LiveStats s;
  {
    std::lock_guard lock(mutex_);
    s = status_of(stage_);
  }
  {
    std::lock_guard lock(counters_mutex_);
    s.offered = offered_;
    s.dropped = dropped_;
  }
  s.queued = queue_.size();
  if (slam_) s.slam = slam_->snapshot();
  return s;
}

std::optional<FeedbackCounters> LivePipeline::feedback_counters() const {
  if (!slam_ || !slam_->feedback) return std::nullopt;
  return slam_->feedback->counters();
}

}  // namespace geoposed::pipeline
