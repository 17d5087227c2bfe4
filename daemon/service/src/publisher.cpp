// Publisher: the composition of the transport (transport.hpp: sockets, loop, client
// queues), the hand-over queue (handover_queue.hpp) and the two protocols
// (pose_protocol.hpp, gpsd_protocol.hpp). It routes each handed-over item to the
// protocols that publish it; it owns no socket and parses no client byte itself.

#include "geoposed/service/publisher.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <optional>
#include <utility>
#include <variant>

#include "geoposed/service/gpsd_protocol.hpp"
#include "geoposed/service/handover_queue.hpp"
#include "geoposed/service/pose_protocol.hpp"
#include "geoposed/service/transport.hpp"

namespace geoposed::service {
namespace {

using Clock = std::chrono::steady_clock;

struct CalibrationItem {
  CameraCalibration calibration;
  std::string name;
};
/// The answer to one client's RecordRequest, back from the record handler.
struct ReplyItem {
  std::uint64_t session_id = 0, request_id = 0;
  RecordOutcome outcome;
};
using Item = std::variant<Geodetic, PoseEstimate, GnssFix, CalibrationItem, StatusReport,
                          PublisherLimits, ReplyItem>;

/// Whether an item is a message published to clients (numbered), not an instruction.
bool is_published_message(const Item& item) {
  return !std::holds_alternative<StatusReport>(item) &&
         !std::holds_alternative<PublisherLimits>(item) && !std::holds_alternative<ReplyItem>(item);
}

// The transport's endpoints, in this order.
constexpr std::size_t kPoseEndpoint = 0, kGpsdEndpoint = 1;

}  // namespace

struct Publisher::Impl {
  PublisherConfig cfg;
  HandoverQueue<Item> handover;
  std::atomic<std::uint64_t> published{0};
  PoseProtocol pose;
  GpsdProtocol gpsd;
  Transport transport;
  bool started = false, stopped = false;

  // ---- loop-thread state: what both protocols' messages are made from ----
  std::optional<Geodetic> origin;
  std::optional<std::int64_t> utc_minus_host;
  std::optional<GnssFix> last_fix;
  std::optional<Eigen::Quaterniond> q_BC;  // the camera's rotation in the body, for gpsd ATT
  std::atomic<std::uint64_t> no_origin_dropped{0};

  explicit Impl(PublisherConfig c)
      : cfg(std::move(c)),
        handover(cfg.handover_capacity, cfg.block_when_full),
        pose(cfg.software_version, cfg.status_period_s, [this] { return counters(); }),
        gpsd(cfg.software_version, cfg.gpsd_rate_hz),
        transport(transport_config(cfg), endpoints(cfg, pose, gpsd),
                  TransportHooks{[this] { drain(); },
                                 [this](Clock::time_point now) { return pose.on_timer(now); },
                                 [this] {
                                   handover.stop_serving();  // nothing drains it from here
                                   drain();
                                 }}) {
    if (cfg.record_handler)
      pose.set_record_handler(
          [this](RecordCommand c, std::uint64_t session_id, std::uint64_t request_id) {
            cfg.record_handler(std::move(c), [this, session_id, request_id](RecordOutcome o) {
              push(ReplyItem{session_id, request_id, std::move(o)});
            });
          });
  }

  static TransportConfig transport_config(const PublisherConfig& c) {
    TransportConfig t;
    t.socket_activation = c.socket_activation;
    t.socket_mode = c.socket_mode;
    t.socket_group = c.socket_group;
    t.client_queue_frames = c.client_queue_frames;
    t.idle_timeout_s = c.idle_timeout_s;
    t.client_send_buffer = c.client_send_buffer;
    return t;
  }

  static std::vector<EndpointConfig> endpoints(const PublisherConfig& c, PoseProtocol& pose,
                                               GpsdProtocol& gpsd) {
    std::vector<EndpointConfig> e(2);
    e[kPoseEndpoint].name = "pose";
    e[kPoseEndpoint].label = "pose socket";
    e[kPoseEndpoint].unix_path = c.socket_path;  // (activation: any socket not named "gpsd")
    e[kPoseEndpoint].max_clients = c.max_clients;
    e[kPoseEndpoint].max_clients_key = "max_clients";
    e[kPoseEndpoint].protocol = &pose;
    e[kGpsdEndpoint].name = "gpsd";
    e[kGpsdEndpoint].label = "gpsd-compatible endpoint";
    e[kGpsdEndpoint].activation_name = "gpsd";
    if (!c.gpsd_address.empty() && c.gpsd_address.front() == '/')
      e[kGpsdEndpoint].unix_path = c.gpsd_address;
    else
      e[kGpsdEndpoint].tcp_address = c.gpsd_address;
    e[kGpsdEndpoint].tcp_address_key = "gpsd address";
    e[kGpsdEndpoint].max_clients = c.max_gpsd_clients;
    e[kGpsdEndpoint].max_clients_key = "max_gpsd_clients";
    e[kGpsdEndpoint].protocol = &gpsd;
    return e;
  }

  PoseStatusCounters counters() const {
    PoseStatusCounters n;
    n.published = published.load();
    n.publish_dropped = handover.dropped() + no_origin_dropped.load();
    n.clients = transport.clients(kPoseEndpoint);
    return n;
  }

  /// Hands an item to the loop (HandoverQueue: drops the oldest, or waits for room).
  void push(Item item) {
    const bool numbered = is_published_message(item);
    const auto r = handover.push(std::move(item), numbered);
    published.fetch_add(1, std::memory_order_relaxed);
    if (r.drops_to_report > 0) warn_handover_dropped(r.drops_to_report);
    if (r.was_empty) transport.wake();
  }

  void warn_handover_dropped(std::uint64_t n) const {
    spdlog::warn(
        "publisher: {} item(s) dropped from the hand-over queue ({} in all): the loop fell "
        "behind; clients see the lost messages as sequence gaps",
        n, handover.dropped());
  }

  // handle(item, sequence): one hand-over item on the loop thread; `sequence` is the
  // Envelope.sequence given to it in push() (0 for the items that are not messages).

  void handle(Geodetic& g, std::uint64_t sequence) {
    origin = g;
    pose.set_origin(g, sequence);
  }

  void handle(PoseEstimate& p, std::uint64_t sequence) {
    if (!origin) {
      if (no_origin_dropped.fetch_add(1) == 0)
        spdlog::warn("poses published before the world origin are dropped");
      return;
    }
    pose.publish(p, sequence);
    if (p.source != PoseSource::kKeyframe && p.frame != PoseFrame::kCamera) {
      FusedState s;  // the body pose: the gpsd endpoint's reports
      s.pose = p;
      s.origin = *origin;
      if (utc_minus_host) s.utc_unix_ns = p.t_ns + *utc_minus_host;
      s.fix = last_fix;
      s.q_BC = q_BC;
      gpsd.publish(s);
    }
  }

  void handle(GnssFix& f, std::uint64_t sequence) {
    if (f.utc_unix_ns) utc_minus_host = *f.utc_unix_ns - f.t_ns;
    last_fix = f;
    pose.publish(f, sequence);
    gpsd.publish(f);
  }

  void handle(CalibrationItem& c, std::uint64_t sequence) {
    pose.publish(c.calibration, c.name, sequence);
    q_BC = Eigen::Quaterniond(c.calibration.T_cam_imu.linear().transpose());  // for gpsd ATT
  }

  void handle(StatusReport& s, std::uint64_t) { pose.set_status(std::move(s)); }

  void handle(ReplyItem& r, std::uint64_t) { pose.reply(r.session_id, r.request_id, r.outcome); }

  void handle(PublisherLimits& l, std::uint64_t) {
    gpsd.set_rate_hz(l.gpsd_rate_hz);
    transport.set_client_queue_frames(l.client_queue_frames);
    pose.set_status_period(l.status_period_s);
  }

  void drain() {
    for (auto& h : handover.take_all())
      std::visit([&](auto& x) { handle(x, h.sequence); }, h.item);
  }
};

Publisher::Publisher(PublisherConfig config) : impl_(std::make_unique<Impl>(std::move(config))) {}

Publisher::~Publisher() { stop(); }

void Publisher::start() {
  Impl& d = *impl_;
  if (d.started) return;
  d.pose.set_start_time(Clock::now());
  d.transport.start();  // throws: nothing started
  d.started = true;
  if (d.handover.start_serving()) d.transport.wake();  // published before start()
}

void Publisher::stop() {
  Impl& d = *impl_;
  if (!d.started || d.stopped) return;
  d.stopped = true;
  d.handover.stop_serving();  // a publish() waiting for room returns; later ones do not wait
  d.transport.stop();
  if (const std::uint64_t unreported = d.handover.take_unreported(); unreported > 0)
    d.warn_handover_dropped(unreported);
}

void Publisher::set_origin(const Geodetic& origin) { impl_->push(origin); }
void Publisher::publish(const PoseEstimate& estimate) { impl_->push(estimate); }
void Publisher::publish(const GnssFix& fix) { impl_->push(fix); }
void Publisher::publish(const CameraCalibration& calibration, const std::string& camera_name) {
  impl_->push(CalibrationItem{calibration, camera_name});
}
void Publisher::publish(const StatusReport& status) { impl_->push(status); }
void Publisher::set_limits(const PublisherLimits& limits) { impl_->push(limits); }

PublisherStats Publisher::stats() const {
  const Impl& d = *impl_;
  PublisherStats s;
  s.published = d.published.load();
  s.handover_dropped = d.handover.dropped();
  s.client_dropped = d.transport.client_dropped();
  s.clients_disconnected_for_errors = d.transport.error_disconnects();
  s.clients = d.transport.clients(kPoseEndpoint);
  s.subscribed = d.pose.subscribed();
  s.gpsd_clients = d.transport.clients(kGpsdEndpoint);
  s.gpsd_watching = d.gpsd.watching();
  return s;
}

std::string Publisher::socket_path() const { return impl_->transport.address(kPoseEndpoint); }

std::string Publisher::gpsd_address() const {
  const Transport& t = impl_->transport;
  // An activated gpsd socket that is not a Unix socket (TCP: geoposed.socket) has no path.
  if (t.activated(kGpsdEndpoint) && t.address(kGpsdEndpoint).empty()) return "(socket-activated)";
  return t.address(kGpsdEndpoint);
}

}  // namespace geoposed::service
