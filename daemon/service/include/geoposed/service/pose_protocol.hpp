#pragma once
// PoseProtocol: the geoposed.v1 client protocol (proto/README.md) on the pose socket:
// a session per client (the Hello greeting, length-prefixed Envelope framing,
// Subscribe and StatusRequest handling, DropNotice where its queue lost frames, Goodbye
// when the server closes it) and the publishing of the pipeline's messages to the
// subscribers of each stream (poses rate-limited per subscription, by pose time).
//
// Invariants: every message is serialized once per publish and the same frame is
// queued to every subscriber; published messages carry the Envelope.sequence given at
// hand-over; the latest origin and calibration are latched (a client subscribing later
// gets them first); a client sending a frame over kMaxClientFrameBytes or one that is
// not an Envelope is disconnected (counted as an error); messages of a newer protocol
// minor are ignored; every RecordRequest gets exactly one RecordReply (to its client,
// while it is connected). Loop thread only, except subscribed(), which any thread may read.
// Knows nothing of sockets: it speaks through each client's Link.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "geoposed/core/calibration.hpp"
#include "geoposed/core/geodesy.hpp"
#include "geoposed/core/gnss_fix.hpp"
#include "geoposed/core/pose_estimate.hpp"
#include "geoposed/v1/geoposed.pb.h"
#include "geoposed/service/protocol.hpp"
#include "geoposed/service/publisher.hpp"

namespace geoposed::service {

/// Largest frame a client may send (a Subscribe is a few bytes).
inline constexpr std::uint32_t kMaxClientFrameBytes = 64 * 1024;

/// The publisher-wide counters a Status carries (from the transport and hand-over).
struct PoseStatusCounters {
  std::uint64_t published = 0;        ///< items handed over
  std::uint64_t publish_dropped = 0;  ///< lost between the pipeline and the clients
  std::uint32_t clients = 0;          ///< pose-socket clients now
};

class PoseProtocol final : public Protocol {
 public:
  using Clock = std::chrono::steady_clock;

  PoseProtocol(std::string software_version, double status_period_s,
               std::function<PoseStatusCounters()> counters);
  ~PoseProtocol() override;

  std::unique_ptr<Session> open(Link& link) override;
  Frame last_words(const std::string& reason) const override;
  std::string activity() const override { return "a subscription"; }

  /// The world frame's origin: to subscribers of poses, camera poses and keyframes;
  /// latched for the Hello and later subscriptions.
  void set_origin(const Geodetic& origin, std::uint64_t sequence);
  /// A pose (body, camera, or keyframe), in the world frame set before.
  /// Precondition: set_origin() was called.
  void publish(const PoseEstimate& pose, std::uint64_t sequence);
  /// A receiver fix (also gives UTC for later poses, the fix state for Status).
  void publish(const GnssFix& fix, std::uint64_t sequence);
  /// A camera calibration: latched for later subscribers.
  void publish(const CameraCalibration& calibration, const std::string& camera_name,
               std::uint64_t sequence);
  /// The pipeline's latest status, for Status messages.
  void set_status(StatusReport status) { status_ = std::move(status); }
  void set_status_period(double seconds) { status_period_s_ = seconds; }
  /// Uptime in Status counts from here.
  void set_start_time(Clock::time_point t) { start_time_ = t; }

  /// A client's RecordRequest goes to `handler` with the client's session id and the
  /// request id; its answer comes back through reply(). Without one, requests are refused.
  using RecordRequestHandler =
      std::function<void(RecordCommand, std::uint64_t session_id, std::uint64_t request_id)>;
  void set_record_handler(RecordRequestHandler handler) { record_handler_ = std::move(handler); }
  /// Sends the RecordReply to session `session_id` if it is still open; the recording it
  /// carries replaces the latched status's.
  void reply(std::uint64_t session_id, std::uint64_t request_id, const RecordOutcome& outcome);

  /// Sends Status to the STATUS subscribers when due; returns when it is next due.
  Clock::time_point on_timer(Clock::time_point now);

  /// Clients with a non-empty subscription now (any thread).
  std::uint32_t subscribed() const { return subscribed_.load(std::memory_order_relaxed); }

 private:
  class PoseSession;
  friend class PoseSession;

  Frame status_frame(const Link& link) const;
  void on_record_request(PoseSession& session, const v1::RecordRequest& request);
  v1::Envelope hello() const;
  /// `f` to every subscriber of `stream`; `pose_t`: a pose, subject to rate bounds.
  void broadcast(v1::Stream stream, const Frame& f, std::optional<TimestampNs> pose_t = {});

  std::string software_version_;
  double status_period_s_;
  std::function<PoseStatusCounters()> counters_;
  std::vector<PoseSession*> sessions_;  // the open ones, in connection order
  std::optional<Geodetic> origin_;
  std::optional<EnuFrame> world_;
  std::optional<std::int64_t> utc_minus_host_;
  std::optional<GnssFix> last_fix_;
  std::optional<Frame> calibration_frame_;
  std::optional<StatusReport> status_;
  Clock::time_point start_time_ = Clock::now();
  std::optional<Clock::time_point> next_status_;
  std::atomic<std::uint32_t> subscribed_{0};
  RecordRequestHandler record_handler_;
  std::uint64_t next_session_id_ = 1;
};

}  // namespace geoposed::service
