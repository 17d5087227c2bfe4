#pragma once
// FanoutSink: hands every output of the fusion stage to several sinks, in order (in
// replay the publishers first, for latency, then the result files; the publisher in `run`).

#include <vector>

#include "geoposed/pipeline/fusion_stage.hpp"

namespace geoposed::pipeline {

class FanoutSink : public PoseSink {
 public:
  explicit FanoutSink(std::vector<PoseSink*> sinks) : sinks_(std::move(sinks)) {}
  void on_filter_pose(const PoseEstimate& b, const fusion::FilterState& x) override {
    for (PoseSink* s : sinks_) s->on_filter_pose(b, x);
  }
  void on_camera_pose(const CameraFrame& f, const PoseEstimate& c) override {
    for (PoseSink* s : sinks_) s->on_camera_pose(f, c);
  }
  void on_gnss_fix(const GnssFix& fix, const std::optional<Eigen::Vector3d>& p) override {
    for (PoseSink* s : sinks_) s->on_gnss_fix(fix, p);
  }
  void on_position_estimate(const PoseEstimate& b) override {
    for (PoseSink* s : sinks_) s->on_position_estimate(b);
  }
  void on_unposed_frame(const CameraFrame& f, TimestampNs t_imu) override {
    for (PoseSink* s : sinks_) s->on_unposed_frame(f, t_imu);
  }
  void on_unposed_imu(const ImuSample& imu) override {
    for (PoseSink* s : sinks_) s->on_unposed_imu(imu);
  }

 private:
  std::vector<PoseSink*> sinks_;
};

}  // namespace geoposed::pipeline
