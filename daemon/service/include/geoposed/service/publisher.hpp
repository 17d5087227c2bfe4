#pragma once
// Publisher: serves the fused state to clients, on the geoposed.v1 pose socket
// (proto/README.md) and optionally on a gpsd-compatible endpoint.
//
// It is a composition (docs/service.md, "Structure"): a protocol-agnostic Transport
// (transport.hpp: sockets, the loop, client queues, limits), the HandoverQueue from the
// pipeline, and one Protocol per endpoint (pose_protocol.hpp, gpsd_protocol.hpp).
//
// Threads: one event-loop thread (epoll) owns every socket and every client. The
// pipeline calls the publish_*() functions from its own threads; they copy the value
// into a bounded hand-over queue (a mutex held for a push, never across I/O) and wake
// the loop through an eventfd. They never block on a client. When the hand-over queue
// is full, by default (live) the oldest item is dropped, counted and logged (rate-
// limited); published messages are numbered (Envelope.sequence) as they are handed
// over, so such a drop is a sequence gap for clients. With block_when_full (replay)
// the caller waits for the loop to make room instead: it then waits for the loop's
// CPU only, never for a client, and never once stop() has begun.
//
// Clients: each has a bounded queue of frames. A client that does not read loses its
// OLDEST frames (counted; it is told with a DropNotice before the next frame it gets,
// and in its Status); a client whose socket fails is dropped; a client that sends a
// malformed or oversized message, or whose input makes its handling fail, is
// disconnected with a logged reason. A client that neither subscribes (pose socket)
// nor enables ?WATCH (gpsd) for idle_timeout_s is closed. Clients over the limit of
// their endpoint are told why (a Goodbye; a gpsd ERROR line) and closed. Nothing one
// client does affects another.
//
// Sockets: the pose socket is taken from systemd socket activation (sd_listen_fds;
// the first stream socket not named "gpsd") when present, else created at
// config.socket_path with config.socket_mode and config.socket_group; a socket the
// publisher created is removed by stop(). The gpsd endpoint is the activated socket
// named "gpsd", else config.gpsd_address ("HOST:PORT" TCP, or an absolute path).

#include <array>
#include <atomic>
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

namespace geoposed::service {

/// The service's recording in a status or a record reply (proto RecordingStatus).
struct RecordingReport {
  struct Stream {
    std::string name;  ///< "imu0", ...
    std::uint64_t rows = 0, offered = 0, dropped = 0;
  };
  bool active = false;
  std::string directory;
  std::vector<Stream> streams;
  std::uint64_t images = 0, dropped = 0;
  double duration_s = 0;
  std::string error;       ///< the write error that stopped it
  std::string stopped_by;  ///< why it ended; empty while active
};

/// A client's RecordRequest (proto README, "Recording").
struct RecordCommand {
  enum class Action { kStart, kStop };
  Action action = Action::kStart;
  std::string directory;  ///< start: the session directory; empty: the configured one
};

/// What became of a RecordCommand.
struct RecordOutcome {
  bool ok = false;
  std::string error;  ///< why not, when !ok
  std::optional<RecordingReport> recording;
};

/// Handles a RecordCommand: called on the publisher's loop thread, so it must not wait
/// (hand the command to a thread of your own); it calls `reply` exactly once, from any
/// thread, and the publisher sends the RecordReply to the client that asked (if it is
/// still connected).
using RecordHandler =
    std::function<void(RecordCommand command, std::function<void(RecordOutcome)> reply)>;

struct PublisherConfig {
  /// The pose socket; empty: none (a gpsd endpoint only), unless one is socket-activated.
  std::string socket_path = "/run/geoposed/geoposed.sock";
  unsigned socket_mode = 0660;
  std::string socket_group;  ///< group name of the socket; empty: the process's group
  /// gpsd-compatible endpoint: "127.0.0.1:2947", "[::1]:2947", "/path/gpsd.sock";
  /// empty: off (unless systemd hands over a socket named "gpsd"). Port 0: any free
  /// port (see Publisher::gpsd_address()).
  std::string gpsd_address;
  bool socket_activation = true;          ///< accept sockets from systemd (LISTEN_FDS)
  std::size_t client_queue_frames = 512;  ///< per-client queue bound
  std::size_t handover_capacity = 8192;   ///< pipeline -> loop bound
  /// A full hand-over queue makes publish*() wait for room (replay: lose nothing)
  /// instead of dropping its oldest item (live: never hold up the estimator).
  bool block_when_full = false;
  std::size_t max_clients = 256;       ///< pose-socket clients at once
  std::size_t max_gpsd_clients = 256;  ///< gpsd-endpoint clients at once (a separate limit)
  /// A client that has no subscription (pose socket) / no ?WATCH enabled (gpsd) and
  /// sends no request for this long is closed [s]; 0: never.
  double idle_timeout_s = 60.0;
  /// SO_SNDBUF of client sockets [bytes]; 0: the system default. Bounds the kernel
  /// memory a stalled client holds, beyond its queue.
  int client_send_buffer = 0;
  double gpsd_rate_hz = 10.0;    ///< TPV/ATT/NMEA rate bound (pose time)
  double status_period_s = 1.0;  ///< Status to STATUS subscribers
  std::string software_version = "0";
  /// Answers the clients' RecordRequests (`geoposed run`); empty: they are refused with
  /// "this server does not record".
  RecordHandler record_handler;
};

/// The pipeline's status, for Status messages (the publisher adds its own counters).
/// The magnetometer calibration in a status (proto Status.mag_calibration).
struct MagCalibrationReport {
  bool converged = false;
  std::array<double, 3> hard_iron_uT{}, hard_iron_sigma_uT{};  ///< b and sqrt(diag(cov))
  int observable_axes = 0;
  bool field_determined = false;
  double field_norm_uT = 0, field_inclination_deg = 0, residual_rms_uT = 0;
  int samples = 0;     ///< samples of this run in the fit
  std::string source;  ///< "stored" (as loaded from `file`) or "learned"
  std::string file;    ///< where it is kept; empty: no state directory
  std::optional<std::int64_t> loaded_saved_unix_ns;  ///< the loaded file's save time
  std::optional<std::int64_t> saved_unix_ns;         ///< the last save of this run
  std::string load_error;  ///< why the stored file was ignored; empty: it was not
};

/// Visual SLAM in a status (proto Status.slam).
struct SlamReport {
  std::string state;  ///< "initialising", "tracking", "lost"
  std::uint64_t frames = 0, frames_tracked = 0, frames_dropped = 0, keyframes = 0,
                map_points = 0, maps = 0, tracking_losses = 0, images_skipped = 0;
};

struct StatusReport {
  struct Sensor {
    std::string name;
    double rate_hz = 0;
    std::uint64_t samples = 0, dropped = 0, errors = 0;
  };
  std::string state;  ///< one line
  bool filter_initialised = false;
  std::vector<Sensor> sensors;
  std::optional<MagCalibrationReport> mag_calibration;  ///< with online calibration only
  std::optional<SlamReport> slam;                       ///< when SLAM runs
  std::optional<RecordingReport> recording;             ///< when the service can record
};

/// The limits that may change while the publisher runs (SIGHUP reload).
struct PublisherLimits {
  double gpsd_rate_hz = 10.0;
  std::size_t client_queue_frames = 512;  ///< a longer queue sheds its excess as frames arrive
  double status_period_s = 1.0;
};

struct PublisherStats {
  std::uint64_t published = 0;         ///< items handed over by the pipeline
  std::uint64_t handover_dropped = 0;  ///< dropped because the loop fell behind (or after stop)
  std::uint64_t client_dropped = 0;    ///< frames dropped from slow clients' queues
  std::uint64_t clients_disconnected_for_errors = 0;
  std::uint32_t clients = 0;        ///< pose-socket clients now
  std::uint32_t subscribed = 0;     ///< of those, clients with a non-empty subscription
  std::uint32_t gpsd_clients = 0;   ///< gpsd clients now
  std::uint32_t gpsd_watching = 0;  ///< of those, clients with ?WATCH enabled
};

class Publisher {
 public:
  explicit Publisher(PublisherConfig config);
  ~Publisher();  ///< stop()
  Publisher(const Publisher&) = delete;
  Publisher& operator=(const Publisher&) = delete;

  /// Opens (or takes over) the sockets and starts the loop thread. Throws
  /// std::runtime_error naming the socket or address on failure.
  void start();
  /// Delivers what was already published (bounded wait), closes every client,
  /// removes the socket it created, joins the loop. Idempotent.
  void stop();

  // ---- called by the pipeline, from any thread; never block on a client (they wait
  // for room in the hand-over queue only with block_when_full) ----
  /// The world frame's origin (needed before poses can be given WGS84 positions;
  /// poses published before it are dropped and counted).
  void set_origin(const Geodetic& origin);
  /// A fused pose: body frame (source kFilter), camera frame, or a keyframe
  /// (source kKeyframe, with keyframe_id and revision).
  void publish(const PoseEstimate& estimate);
  void publish(const GnssFix& fix);
  void publish(const CameraCalibration& calibration, const std::string& camera_name = "cam0");
  void publish(const StatusReport& status);
  /// New limits, applied on the loop thread in order with what was published before.
  void set_limits(const PublisherLimits& limits);

  PublisherStats stats() const;
  /// The pose socket's path (as configured, or the activated socket's).
  std::string socket_path() const;
  /// The gpsd endpoint actually bound ("127.0.0.1:40123", a path), empty when off.
  std::string gpsd_address() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace geoposed::service
