#include "geoposed/pipeline/replay.hpp"

#include <fmt/format.h>

#include <atomic>
#include <cmath>
#include <iomanip>
#include <memory>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "geoposed/core/error.hpp"
#include "geoposed/core/session_reader.hpp"
#include "geoposed/core/tum.hpp"
#include "geoposed/pipeline/bounded_queue.hpp"
#include "geoposed/pipeline/fanout_sink.hpp"
#include "geoposed/pipeline/fusion_trace.hpp"
#include "geoposed/pipeline/point_cloud_ply.hpp"
#include "geoposed/pipeline/pacer.hpp"
#include "geoposed/pipeline/replay_outputs.hpp"
#include "geoposed/pipeline/slam_feedback.hpp"
#include "geoposed/pipeline/slam_stage.hpp"
#include "slam_links.hpp"

namespace geoposed::pipeline {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// Session-clock gaps reported one by one (all are counted).
constexpr std::uint64_t kGapsReported = 10;

/// The reader side: next sample in session order, paced; ground truth is not read.
/// A pacing wait ends early when `stop` returns true; session-clock gaps are not
/// waited out (Pacer), the first kGapsReported are reported to `warn`.
class ReplaySource {
 public:
  ReplaySource(SessionLayout layout, double speed, Pacer::StopFn stop,
               std::function<void(const std::string&)> warn)
      : reader_(std::move(layout), SessionReader::Options{.include_ground_truth = false}),
        pacer_(speed > 0 ? speed : std::numeric_limits<double>::infinity(), std::move(stop)),
        warn_(std::move(warn)) {}

  std::optional<Sample> next() {
    const auto t0 = Clock::now();
    std::optional<Sample> s = reader_.next();
    busy_s_ += seconds_since(t0);
    if (s) {
      const TimestampNs t = timestamp_of(*s);
      if (!first_) first_ = t;
      last_ = t;
      const std::uint64_t gaps = pacer_.gaps_skipped();
      pacer_.wait_for(t);  // cut short by a stop: the sample is still handed on
      if (pacer_.gaps_skipped() != gaps) report_gap();
    }
    return s;
  }
  double busy_s() const { return busy_s_; }
  double duration_s() const { return first_ ? to_seconds(last_ - *first_) : 0.0; }
  std::uint64_t pacing_gaps_skipped() const { return pacer_.gaps_skipped(); }
  const SessionReader& reader() const { return reader_; }

 private:
  void report_gap() const {
    const std::uint64_t n = pacer_.gaps_skipped();
    if (!warn_ || n > kGapsReported) return;
    warn_(
        fmt::format("session clock jumps by {:.3f} s (from {} to {} ns): not waited out "
                    "when pacing (longer than {} s){}",
                    to_seconds(pacer_.last_gap_to_ns() - pacer_.last_gap_from_ns()),
                    pacer_.last_gap_from_ns(), pacer_.last_gap_to_ns(), to_seconds(kMaxPacedGap),
                    n == kGapsReported ? "; further jumps are counted, not reported" : ""));
  }

  SessionReader reader_;
  Pacer pacer_;
  std::function<void(const std::string&)> warn_;
  double busy_s_ = 0;
  std::optional<TimestampNs> first_;
  TimestampNs last_ = 0;
};

nlohmann::ordered_json counters_json(const fusion::EstimatorCounters& c) {
  const auto upd = [](const fusion::UpdateCounters& u) {
    return nlohmann::ordered_json{{"accepted", u.accepted},
                                  {"rejected_gate", u.rejected_gate},
                                  {"rejected_numerics", u.rejected_numerics},
                                  {"rejected_precheck", u.rejected_precheck},
                                  {"forced", u.forced}};
  };
  return {{"imu_used", c.imu_used},
          {"imu_dropped_non_finite", c.imu_dropped_non_finite},
          {"imu_dropped_absurd", c.imu_dropped_absurd},
          {"imu_dropped_time", c.imu_dropped_time},
          {"imu_dropped_gap", c.imu_dropped_gap},
          {"gnss_fixes", c.gnss_fixes},
          {"gnss_rejected_quality", c.gnss_rejected_quality},
          {"measurements_too_old", c.measurements_too_old},
          {"measurements_before_init", c.measurements_before_init},
          {"rewinds", c.rewinds},
          {"yaw_resets", c.yaw_resets},
          {"mag_after_yaw_reset", c.mag_after_yaw_reset},
          {"mag_uncalibrated", c.mag_uncalibrated},
          {"mag_calibration_samples", c.mag_calibration_samples},
          {"mag_calibration_disturbed", c.mag_calibration_disturbed},
          {"mag_disturbed_norm", c.mag_disturbed_norm},
          {"mag_disturbed_inclination", c.mag_disturbed_inclination},
          {"gnss_position", upd(c.gnss_position)},
          {"gnss_velocity", upd(c.gnss_velocity)},
          {"mag_heading", upd(c.mag_heading)},
          {"zupt", upd(c.zupt)},
          {"zero_rate", upd(c.zero_rate)},
          {"pose", upd(c.pose)}};
}

/// summary.json's slam.feedback: the switch, what was fed, and the filter's verdict.
nlohmann::ordered_json feedback_json(const SlamFeedbackConfig& config, const FeedbackCounters& c,
                                     const fusion::Estimator* estimator) {
  if (!config.enabled) return {{"enabled", false}};
  nlohmann::ordered_json j = {{"enabled", true},
                              {"mode", to_string(config.mode)},
                              {"delay_s", to_seconds(config.delay_ns)},
                              {"period_s", to_seconds(config.period_ns)},
                              {"sigma_deg", config.orientation_sigma_rad * 180.0 / M_PI},
                              {"prior_share", config.prior_share}};
  if (config.mode == SlamFeedbackMode::kPose) j["sigma_m"] = config.position_sigma_m;
  const fusion::UpdateCounters u = estimator ? estimator->counters().pose : fusion::UpdateCounters{};
  j["frames"] = c.frames;
  j["measurements"] = c.measurements;
  j["applied"] = u.accepted;
  j["rejected_gate"] = u.rejected_gate;
  j["rejected_numerics"] = u.rejected_numerics;
  j["no_slam_pose"] = c.no_slam_pose;
  j["skipped_period"] = c.skipped_period;
  j["late"] = c.late;
  j["pending_at_end"] = c.pending_at_end;
  return j;
}

}  // namespace

ReplayResult run_replay(const ReplayOptions& options) {
  const auto wall_start = Clock::now();
  SessionLayout layout = open_session(options.session);
  if (options.warn)
    for (const std::string& note : layout.notes) options.warn(note);

  FusionStageConfig config;
  config.calibration = merge_calibration(layout.metadata.calibration, options.config_calibration);
  config.origin = layout.metadata.origin;
  if (!config.origin && options.config_origin) {
    config.origin = options.config_origin;
    config.origin_source = OriginSource::kConfig;
  }
  config.tune = options.tune;
  config.pose_at_imu = options.pose_at_imu;
  config.pose_rate_hz = options.pose_rate_hz;
  std::optional<FusionTrace> trace;
  if (options.fusion_trace) {
    trace.emplace(*options.fusion_trace);
    config.on_fix_trace = [&trace](const GnssFix& fix, const fusion::Estimator& e) {
      trace->add(fix, e);
    };
  }

  // SLAM, unless --no-slam or the session cannot have it (no usable cam0: said why).
  SlamFanout slam_fanout;
  std::unique_ptr<SlamStage> slam;
  std::string slam_note = "disabled (--no-slam, or slam.enabled: false in --config)";
  if (options.slam) {
    try {
      // Vision-only start only without GNSS: with a receiver SLAM waits for the priors.
      slam = std::make_unique<SlamStage>(config.calibration, slam_fanout, options.warn,
                                         !layout.has(StreamId::kGnss0));
    } catch (const std::invalid_argument& e) {
      slam_note = std::string("not run: ") + e.what();
      if (options.warn) options.warn("SLAM " + slam_note + "; running fusion only");
    }
  }

  // The result files are written as the replay goes (opened now: a bad --out fails
  // before any work is done).
  std::optional<ReplayOutputs> outputs;
  if (options.out) outputs.emplace(*options.out, output_reorder_window_ns(config), slam != nullptr);
  slam_fanout.sinks.assign(options.extra_slam_sinks.begin(), options.extra_slam_sinks.end());
  if (outputs) slam_fanout.sinks.push_back(&*outputs);

  // SLAM's input: on its own thread behind a queue (push: nothing dropped), or inline.
  std::optional<BoundedQueue<SlamInput>> slam_queue;
  if (slam && !options.sequential) slam_queue.emplace(options.slam_queue_capacity);
  double slam_busy_s = 0;
  const auto run_slam = [&](const SlamInput& in) {
    const auto t0 = Clock::now();
    slam->process(in);
    slam_busy_s += seconds_since(t0);
    if (options.status) options.status->update_slam(slam->status());
  };
  // Feedback: SLAM's result for frame t_k reaches the filter before the first sample
  // after t_k + D; the fusion side waits for it there (so threads and speed do not matter).
  std::optional<FeedbackSchedule> feedback;
  std::optional<FeedbackPoster> feedback_poster;
  if (slam && options.slam_feedback.enabled) {
    feedback.emplace(options.slam_feedback.delay_ns, FeedbackSchedule::Policy::kWait);
    const Pose T_B_C = config.calibration.cam0
                           ? Pose::from_isometry(config.calibration.cam0->T_cam_imu.inverse())
                           : Pose{};
    feedback_poster.emplace(*feedback, options.slam_feedback, T_B_C);
    slam_fanout.sinks.push_back(&*feedback_poster);
  }
  SlamFeed feed([&](SlamInput in) {
    // Only frames with the filter's pose get a SLAM result back (FeedbackPoster): SLAM
    // passes over the others (or, without GNSS, starts vision-only: nothing to feed back).
    if (feedback)
      if (const auto* f = std::get_if<SlamFrameInput>(&in); f && f->camera.initialised)
        feedback->expect(f->camera.t_ns);
    if (slam_queue)
      slam_queue->push(std::move(in));  // false only once SLAM failed (its error is rethrown)
    else
      run_slam(in);
  });

  // The publishers first (latency), the result files (order does not matter to them),
  // then SLAM's feed.
  std::vector<PoseSink*> sinks(options.extra_sinks.begin(), options.extra_sinks.end());
  if (outputs) sinks.push_back(&*outputs);
  if (slam) sinks.push_back(&feed);
  FanoutSink fanout(sinks);
  FusionStage stage(config, fanout);
  // Reading stops on options.stop, or when the fusion side failed (a pacing wait must
  // not hold up the error).
  std::atomic<bool> fusion_failed{false};
  const auto stopping = [&] {
    return (options.stop && options.stop->load()) || fusion_failed.load();
  };
  ReplaySource source(layout, options.speed, stopping, options.warn);
  double fusion_busy_s = 0;

  std::vector<fusion::PoseMeasurement> due;
  double feedback_wait_s = 0;
  const auto fuse = [&](const Sample& s) {
    if (feedback) {
      const auto w0 = Clock::now();
      due.clear();
      feedback->take_due(timestamp_of(s), due);
      feedback_wait_s += seconds_since(w0);
      for (const fusion::PoseMeasurement& m : due) stage.add_pose(m);
    }
    const auto t0 = Clock::now();
    stage.process(s);
    if (options.status) options.status->update(status_of(stage));
    fusion_busy_s += seconds_since(t0);
  };

  const auto next = [&]() -> std::optional<Sample> {
    if (stopping()) return std::nullopt;
    std::optional<Sample> s = source.next();
    if (s && options.on_enqueue) options.on_enqueue(*s);
    return s;
  };

  std::exception_ptr slam_error;
  std::thread slam_thread;
  if (slam_queue)
    slam_thread = std::thread([&] {
      try {
        while (auto in = slam_queue->pop()) run_slam(*in);
      } catch (...) {
        slam_error = std::current_exception();
        fusion_failed.store(true);
        if (feedback) feedback->close();  // the fusion side must not wait for it
      }
      slam_queue->close();
    });
  const auto stop_slam_thread = [&] {
    if (feedback) feedback->finish();  // what is still due after the last sample: dropped
    if (slam_queue) slam_queue->close();
    if (slam_thread.joinable()) slam_thread.join();
  };

  try {
  if (options.sequential) {
    while (auto s = next()) fuse(*s);
  } else {
    BoundedQueue<Sample> queue(options.queue_capacity);
    std::exception_ptr reader_error;
    std::thread reader([&] {
      try {
        while (auto s = next())
          if (!queue.push(std::move(*s))) break;
      } catch (...) {
        reader_error = std::current_exception();
      }
      queue.close();
    });
    try {
      while (auto s = queue.pop()) fuse(*s);
    } catch (...) {
      fusion_failed.store(true);
      queue.close();
      reader.join();
      throw;
    }
    reader.join();
    if (reader_error) std::rethrow_exception(reader_error);
  }
  {
    const auto t0 = Clock::now();
    stage.finish();
    if (options.status) options.status->update(status_of(stage));
    fusion_busy_s += seconds_since(t0);
  }
  } catch (...) {
    stop_slam_thread();
    throw;
  }
  stop_slam_thread();  // drains what is queued
  if (slam_error) std::rethrow_exception(slam_error);
  if (slam) {
    const auto t0 = Clock::now();
    slam->finish();  // the global bundle adjustment
    slam_busy_s += seconds_since(t0);
    if (options.status) options.status->update_slam(slam->status());
  }

  ReplayResult result;
  result.stats = stage.stats();
  result.origin_known = stage.origin().has_value();
  if (stage.origin()) result.origin = *stage.origin();
  result.origin_source = stage.origin_source();
  result.session_duration_s = source.duration_s();

  double write_s = 0;  // what is left at the end (the rows are written during fusion)
  if (trace) trace->finish();
  if (outputs) {
    const auto t0 = Clock::now();
    outputs->finish();
    write_s = seconds_since(t0);
    result.output_rows_late = outputs->late_rows();
    if (result.output_rows_late > 0 && options.warn)
      options.warn(
          fmt::format("{} result rows came later than the {:.1f} s reorder window and "
                      "were written out of time order",
                      result.output_rows_late, to_seconds(output_reorder_window_ns(config))));
  }
  result.pacing_gaps_skipped = source.pacing_gaps_skipped();
  result.timings = {{"read", source.busy_s()}, {"fusion", fusion_busy_s}, {"write", write_s}};
  if (slam) {
    result.timings.push_back({"slam", slam_busy_s});
    result.slam_ran = true;
    result.slam = slam->stats();
  }
  if (feedback) {
    result.feedback = feedback->counters();
    result.timings.push_back({"fusion_waiting_for_slam", feedback_wait_s});
  }
  result.wall_time_s = seconds_since(wall_start);

  nlohmann::ordered_json j;
  if (result.origin_known)
    j["origin"] = {{"latitude_deg", result.origin.latitude_deg},
                   {"longitude_deg", result.origin.longitude_deg},
                   {"height_m", result.origin.height_m}};
  else
    j["origin"] = nullptr;
  j["origin_source"] = to_string(result.origin_source);
  j["session"] = options.session.string();
  j["session_duration_s"] = result.session_duration_s;
  j["wall_time_s"] = result.wall_time_s;
  j["real_time_factor"] =
      result.wall_time_s > 0 ? result.session_duration_s / result.wall_time_s : 0.0;
  j["speed"] = options.speed > 0 && std::isfinite(options.speed)
                   ? nlohmann::ordered_json(options.speed)
                   : nlohmann::ordered_json("max");
  const std::vector<StampedPose> keyframes =
      slam ? slam->keyframes() : std::vector<StampedPose>{};
  if (slam) {
    const SlamStageStats& s = result.slam;
    nlohmann::ordered_json skipped_images = nlohmann::ordered_json::object();
    for (const auto& [reason, n] : s.images_skipped) skipped_images[reason] = n;
    j["slam"] = {{"frames", s.frames},
                 {"frames_tracked", s.frames_tracked},
                 {"camera_rows_slam", outputs ? outputs->camera_rows_from_slam() : 0},
                 {"camera_rows_filter",
                  outputs ? outputs->camera_rows() - outputs->camera_rows_from_slam() : 0},
                 {"camera_rows_reanchored", outputs ? outputs->camera_rows_reanchored() : 0},
                 {"keyframes", keyframes.size()},
                 {"map_points", s.map_points},
                 {"maps", s.maps},
                 {"tracking_losses", s.tracking_losses},
                 {"recoveries", s.recoveries},
                 {"map_resets", s.map_resets},
                 {"gate_rejections", s.gate_rejections},
                 {"gnss_fixes", s.gnss_fixes},
                 {"frames_without_prior", s.frames_without_prior},
                 {"vision_only",
                  {{"maps", s.vision_only_maps},
                   {"frames", s.frames_vision_only},
                   {"frames_rotation_only", s.frames_rotation_only},
                   {"note", s.frames_vision_only > 0
                                ? "SLAM poses without the filter's priors: W is the first "
                                  "frame's camera centre, gravity-aligned from the IMU, "
                                  "arbitrary scale; not metric, not geo-registered"
                                : ""}}},
                 {"images_skipped", skipped_images},
                 {"loop_candidates_tried", s.loop_candidates_tried},
                 {"loop_verified", s.loop_verified},
                 {"loop_closures", s.loop_closures},
                 {"feedback",
                  feedback_json(options.slam_feedback, result.feedback, stage.estimator())},
                 {"timings_s",
                  {{"image_load", s.timings.image_load_s},
                   {"front_end", s.timings.front_end_s},
                   {"tracking", s.timings.tracking_s},
                   {"local_ba", s.timings.local_ba_s},
                   {"global_ba", s.timings.global_ba_s},
                   {"loop_closure", s.timings.loop_closure_s}}}};
  } else {
    j["slam"] = slam_note;
  }
  j["frames_processed"] = result.stats.frames_posed;
  j["frames_seen"] = result.stats.frames;
  j["keyframes"] = keyframes.size();
  j["imu_samples"] = result.stats.imu_samples;
  j["imu_before_origin"] = result.stats.imu_before_origin;
  j["mag_samples"] = result.stats.mag_samples;
  j["nmea_sentences"] = result.stats.nmea_sentences;
  j["pps_edges"] = result.stats.pps_edges;
  j["gnss_fixes"] = result.stats.gnss_fixes_with_position;
  j["gnss_epochs"] = result.stats.gnss_fixes;
  j["filter_poses"] = result.stats.filter_poses;
  j["position_estimates"] = result.stats.position_estimates;  // filter_position.csv rows
  j["pacing_gaps_skipped"] = result.pacing_gaps_skipped;
  if (outputs) j["result_rows_late"] = result.output_rows_late;
  j["nmea_rejected"] = stage.nmea().parser_stats().summary();
  if (const fusion::Estimator* e = stage.estimator()) {
    j["filter_initialised"] = e->initialised();
    j["filter_init_method"] = e->init_method();
    j["filter_counters"] = counters_json(e->counters());
    j["mag_declination"] = {{"source", e->declination_source()},
                            {"deg", e->declination_rad() * 180.0 / M_PI}};
    if (const auto& ref = e->field_reference())
      j["mag_field_reference"] = {{"source", "wmm"},
                                  {"norm_uT", ref->norm_uT},
                                  {"norm_sigma_uT", ref->norm_sigma_uT},
                                  {"inclination_deg", ref->inclination_rad * 180.0 / M_PI},
                                  {"inclination_sigma_deg", ref->inclination_sigma_rad * 180.0 / M_PI}};
    else
      j["mag_field_reference"] = {{"source", "none"}};
    const fusion::MagCalibration& mc = e->mag_calibration();
    j["mag_calibration"] = {
        {"converged", mc.converged},
        {"hard_iron_uT", {mc.hard_iron_uT.x(), mc.hard_iron_uT.y(), mc.hard_iron_uT.z()}},
        {"hard_iron_sigma_uT",
         {std::sqrt(mc.hard_iron_cov(0, 0)), std::sqrt(mc.hard_iron_cov(1, 1)),
          std::sqrt(mc.hard_iron_cov(2, 2))}},
        {"field_norm_uT", mc.field_norm_uT},
        {"field_inclination_deg", mc.field_inclination_rad * 180.0 / M_PI},
        {"residual_rms_uT", mc.residual_rms_uT},
        {"samples", mc.samples},
        {"observable_axes", mc.observable_axes},
        {"field_referenced", mc.field_referenced}};
  } else {
    j["filter_initialised"] = false;
  }
  nlohmann::ordered_json stages = nlohmann::ordered_json::object();
  for (const StageTiming& t : result.timings) stages[t.name + "_s"] = t.busy_s;
  j["stage_timings"] = stages;
  nlohmann::ordered_json skipped = nlohmann::ordered_json::object();
  for (StreamId id : layout.streams) {
    const StreamStats& st = source.reader().stats(id);
    if (st.skipped) skipped[folder_name(id)] = st.skipped_by_reason;
  }
  j["skipped_rows"] = skipped;
  result.summary_json = j.dump(2) + "\n";
  if (options.out) {
    if (slam) {
      write_tum(*options.out / "keyframes.tum", keyframes,
                "geoposed keyframes: T_W_C (W = ENU at the origin), final (after the global "
                "bundle adjustment)");
      write_point_cloud_ply(*options.out / "map.ply", slam->map_points(),
                            "geoposed SLAM map points p_W (W = ENU at the origin, m)");
    } else {
      write_tum(*options.out / "keyframes.tum", {}, "geoposed keyframes: T_W_C; none: SLAM " + slam_note);
    }
    std::ofstream summary(*options.out / "summary.json", std::ios::binary);
    summary << result.summary_json;
    if (!summary) throw InputError(*options.out / "summary.json", "write failed");
  }
  return result;
}

}  // namespace geoposed::pipeline
