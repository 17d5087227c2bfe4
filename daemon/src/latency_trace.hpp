#pragma once
// LatencyTrace: for `replay --latency-trace FILE`, when each IMU sample entered the
// pipeline (its hand-over to the bounded queue, after pacing) and when the body pose of
// that sample's time was ready to be handed to the publisher (this sink runs just before
// the publishing sink), both on CLOCK_MONOTONIC. A client on
// the same machine that stamps each received pose with CLOCK_MONOTONIC gets the
// end-to-end latency by joining on the pose time (tests/daemon/service/
// pipeline_latency_bench.cpp does). Recording costs one clock read and one deque push
// per sample on the thread concerned; the two sides use separate containers (reader
// thread, fusion thread) and are joined after the replay.

#include <cstdio>
#include <deque>
#include <filesystem>
#include <stdexcept>
#include <unordered_map>
#include <utility>
#include <variant>

#include "geoposed/core/error.hpp"
#include "geoposed/core/samples.hpp"
#include "geoposed/core/time.hpp"
#include "geoposed/pipeline/fusion_stage.hpp"

namespace geoposed {

class LatencyTrace : public pipeline::PoseSink {
 public:
  /// Reader thread: a sample is about to be queued.
  void on_enqueue(const Sample& s) {
    if (const auto* imu = std::get_if<ImuSample>(&s))
      enqueued_.emplace_back(imu->t_ns, monotonic_now());
  }
  /// Fusion thread, just before the publishing sink: the pose is computed.
  void on_filter_pose(const PoseEstimate& body, const fusion::FilterState&) override {
    published_.emplace_back(body.t_ns, monotonic_now());
  }
  void on_camera_pose(const CameraFrame&, const PoseEstimate&) override {}
  void on_gnss_fix(const GnssFix&, const std::optional<Eigen::Vector3d>&) override {}

  /// CSV `t_ns,enqueued_ns,pose_ns`: one row per IMU sample; pose_ns empty when
  /// no pose of that time was produced (filter not initialised yet).
  void write(const std::filesystem::path& path) const {
    std::unordered_map<TimestampNs, TimestampNs> published;
    published.reserve(published_.size());
    for (const auto& [t, when] : published_) published.emplace(t, when);  // first one per t
    std::FILE* f = std::fopen(path.c_str(), "w");
    if (!f) throw InputError(path, "cannot write the latency trace");
    std::fprintf(f, "t_ns,enqueued_ns,pose_ns\n");
    for (const auto& [t, when] : enqueued_) {
      const auto it = published.find(t);
      if (it == published.end())
        std::fprintf(f, "%lld,%lld,\n", static_cast<long long>(t), static_cast<long long>(when));
      else
        std::fprintf(f, "%lld,%lld,%lld\n", static_cast<long long>(t), static_cast<long long>(when),
                     static_cast<long long>(it->second));
    }
    if (std::fclose(f) != 0) throw InputError(path, "write failed");
  }

 private:
  std::deque<std::pair<TimestampNs, TimestampNs>> enqueued_;   // reader thread
  std::deque<std::pair<TimestampNs, TimestampNs>> published_;  // fusion thread
};

}  // namespace geoposed
