#include "geoposed/service/pose_protocol.hpp"

#include <algorithm>
#include <bitset>
#include <cmath>
#include <limits>
#include <utility>

#include "geoposed/proto/convert.hpp"
#include "geoposed/proto/framing.hpp"
#include "geoposed/service/rate.hpp"

namespace geoposed::service {
namespace {

Frame make_frame(const v1::Envelope& e) { return make_frame_of(proto::encode_frame(e)); }

v1::Vector3 vector3(const std::array<double, 3>& a) {
  v1::Vector3 v;
  v.set_x(a[0]);
  v.set_y(a[1]);
  v.set_z(a[2]);
  return v;
}

/// `seconds` (a configuration value) as a clock duration, saturated to [0, one year].
PoseProtocol::Clock::duration duration_of_seconds(double seconds) {
  constexpr double kYear = 365.0 * 86400.0;
  const double s = std::isnan(seconds) ? 0.0 : std::clamp(seconds, 0.0, kYear);
  return std::chrono::duration_cast<PoseProtocol::Clock::duration>(
      std::chrono::duration<double>(s));
}

void fill(v1::RecordingStatus& m, const RecordingReport& r) {
  m.set_active(r.active);
  m.set_directory(r.directory);
  for (const RecordingReport::Stream& x : r.streams) {
    v1::RecordingStream& s = *m.add_streams();
    s.set_name(x.name);
    s.set_rows(x.rows);
    s.set_offered(x.offered);
    s.set_dropped(x.dropped);
  }
  m.set_images(r.images);
  m.set_dropped(r.dropped);
  m.set_duration_s(r.duration_s);
  m.set_error(r.error);
  m.set_stopped_by(r.stopped_by);
}

}  // namespace

class PoseProtocol::PoseSession final : public Session {
 public:
  PoseSession(PoseProtocol& protocol, Link& link, std::uint64_t id)
      : p_(protocol), link_(link), id_(id) {}
  ~PoseSession() override { leave(); }

  void greet() override { link_.send(make_frame(p_.hello())); }

  void on_input(std::string_view bytes) override {
    decoder_.feed(bytes.data(), bytes.size());
    v1::Envelope e;
    for (;;) {
      const auto r = decoder_.next(e);
      if (r == proto::FrameDecoder::Result::kNeedMore) return;
      if (r == proto::FrameDecoder::Result::kError) {
        link_.close("protocol error: " + decoder_.error(), true);
        return;
      }
      link_.note_request();
      if (e.has_subscribe()) {
        if (!subscribe(e.subscribe())) return;
      } else if (e.has_status_request()) {
        if (!link_.send(p_.status_frame(link_))) return;
      } else if (e.has_record_request()) {
        p_.on_record_request(*this, e.record_request());
        if (!link_.is_open()) return;
      }
      // Anything else (a newer client's message) is ignored.
    }
  }

  bool active() const override { return streams_.any(); }

  Frame drop_notice(std::uint64_t dropped, std::uint64_t dropped_total) override {
    v1::Envelope e;
    e.mutable_drop_notice()->set_dropped(dropped);
    e.mutable_drop_notice()->set_dropped_total(dropped_total);
    return make_frame(e);
  }

  void on_close() override {
    if (streams_.any()) p_.subscribed_.fetch_sub(1, std::memory_order_relaxed);
    streams_.reset();
    leave();
  }

  bool wants(v1::Stream s) const { return streams_[static_cast<std::size_t>(s)]; }
  Link& link() { return link_; }
  std::uint64_t id() const { return id_; }

  /// Whether a pose of `stream` at `t` is due under the subscription's rate bound
  /// (and if so, counts it as sent).
  bool pose_due(v1::Stream stream, TimestampNs t) {
    if (!(max_rate_hz_ > 0)) return true;
    TimestampNs& last = last_pose_t_[stream == v1::STREAM_CAMERA_POSE ? 1 : 0];
    const DurationNs gap = period_ns_of_rate(max_rate_hz_);
    if (last != std::numeric_limits<TimestampNs>::min() && t - last < gap) return false;
    last = t;
    return true;
  }

 private:
  void leave() {
    auto& s = p_.sessions_;
    s.erase(std::remove(s.begin(), s.end(), this), s.end());
  }

  /// A Subscribe replaces the subscription; the latched origin and calibration follow.
  /// False when the link closed.
  bool subscribe(const v1::Subscribe& sub) {
    const bool was = streams_.any();
    streams_.reset();
    for (int s : sub.streams())
      if (s > 0 && s < 16) streams_.set(static_cast<std::size_t>(s));
    if (was != streams_.any())
      (was ? p_.subscribed_.fetch_sub(1, std::memory_order_relaxed)
           : p_.subscribed_.fetch_add(1, std::memory_order_relaxed));
    max_rate_hz_ = sub.max_rate_hz() > 0 ? sub.max_rate_hz() : 0;
    if (p_.origin_ &&
        (wants(v1::STREAM_POSE) || wants(v1::STREAM_CAMERA_POSE) || wants(v1::STREAM_KEYFRAME))) {
      v1::Envelope o;
      *o.mutable_origin()->mutable_origin() = proto::to_message(*p_.origin_);
      if (!link_.send(make_frame(o))) return false;
    }
    if (p_.calibration_frame_ && wants(v1::STREAM_CALIBRATION))
      if (!link_.send(*p_.calibration_frame_)) return false;
    return true;
  }

  PoseProtocol& p_;
  Link& link_;
  std::uint64_t id_;
  proto::FrameDecoder decoder_{kMaxClientFrameBytes};
  std::bitset<16> streams_;
  double max_rate_hz_ = 0;
  TimestampNs last_pose_t_[2] = {std::numeric_limits<TimestampNs>::min(),
                                 std::numeric_limits<TimestampNs>::min()};
};

PoseProtocol::PoseProtocol(std::string software_version, double status_period_s,
                           std::function<PoseStatusCounters()> counters)
    : software_version_(std::move(software_version)),
      status_period_s_(status_period_s),
      counters_(std::move(counters)) {}

PoseProtocol::~PoseProtocol() = default;

std::unique_ptr<Session> PoseProtocol::open(Link& link) {
  auto s = std::make_unique<PoseSession>(*this, link, next_session_id_++);
  sessions_.push_back(s.get());
  return s;
}

Frame PoseProtocol::last_words(const std::string& reason) const {
  v1::Envelope e;
  e.mutable_goodbye()->set_reason(reason);
  return make_frame(e);
}

void PoseProtocol::on_record_request(PoseSession& session, const v1::RecordRequest& request) {
  RecordCommand c;
  std::string refused;
  switch (request.action()) {
    case v1::RecordRequest::ACTION_START:
      c.action = RecordCommand::Action::kStart;
      c.directory = request.directory();
      break;
    case v1::RecordRequest::ACTION_STOP:
      c.action = RecordCommand::Action::kStop;
      break;
    default:
      refused = "RecordRequest.action: " + std::to_string(request.action()) +
                " is not START (1) or STOP (2)";
  }
  if (refused.empty() && !record_handler_)
    refused = "this server does not record (only `geoposed run` does)";
  if (!refused.empty()) {
    RecordOutcome o;
    o.error = refused;
    reply(session.id(), request.request_id(), o);
    return;
  }
  record_handler_(std::move(c), session.id(), request.request_id());
}

void PoseProtocol::reply(std::uint64_t session_id, std::uint64_t request_id,
                         const RecordOutcome& outcome) {
  // The latched status follows at once (the next periodic one would be up to a period
  // late): a `status` right after `record stop` shows the stopped recording.
  if (outcome.recording && status_) status_->recording = outcome.recording;
  const auto it = std::find_if(sessions_.begin(), sessions_.end(),
                               [&](const PoseSession* s) { return s->id() == session_id; });
  if (it == sessions_.end()) return;  // the client went away
  v1::Envelope e;
  v1::RecordReply& r = *e.mutable_record_reply();
  r.set_request_id(request_id);
  r.set_ok(outcome.ok);
  r.set_error(outcome.error);
  if (outcome.recording) fill(*r.mutable_recording(), *outcome.recording);
  (*it)->link().send(make_frame(e));
}

v1::Envelope PoseProtocol::hello() const {
  v1::Envelope e;
  auto* h = e.mutable_hello();
  h->set_protocol_major(proto::kProtocolMajor);
  h->set_protocol_minor(proto::kProtocolMinor);
  h->set_software_version(software_version_);
  for (auto s : {v1::STREAM_POSE, v1::STREAM_CAMERA_POSE, v1::STREAM_GNSS, v1::STREAM_KEYFRAME,
                 v1::STREAM_CALIBRATION, v1::STREAM_STATUS})
    h->add_capabilities(s);
  h->set_max_message_bytes(proto::kMaxFrameBytes);
  if (origin_) *h->mutable_origin() = proto::to_message(*origin_);
  return e;
}

Frame PoseProtocol::status_frame(const Link& link) const {
  v1::Envelope e;
  v1::Status& s = *e.mutable_status();
  s.set_uptime_s(std::chrono::duration<double>(Clock::now() - start_time_).count());
  if (status_) {
    s.set_state(status_->state);
    s.set_filter_initialised(status_->filter_initialised);
    for (const auto& x : status_->sensors) {
      auto* m = s.add_sensors();
      m->set_name(x.name);
      m->set_rate_hz(x.rate_hz);
      m->set_samples(x.samples);
      m->set_dropped(x.dropped);
      m->set_errors(x.errors);
    }
    if (const auto& c = status_->mag_calibration) {
      v1::MagCalibrationStatus& m = *s.mutable_mag_calibration();
      m.set_converged(c->converged);
      *m.mutable_hard_iron_ut() = vector3(c->hard_iron_uT);
      *m.mutable_hard_iron_sigma_ut() = vector3(c->hard_iron_sigma_uT);
      m.set_observable_axes(static_cast<std::uint32_t>(c->observable_axes));
      m.set_field_determined(c->field_determined);
      m.set_field_norm_ut(c->field_norm_uT);
      m.set_field_inclination_deg(c->field_inclination_deg);
      m.set_residual_rms_ut(c->residual_rms_uT);
      m.set_samples(static_cast<std::uint32_t>(std::max(c->samples, 0)));
      m.set_source(c->source);
      m.set_file(c->file);
      if (c->loaded_saved_unix_ns) m.set_loaded_saved_unix_ns(*c->loaded_saved_unix_ns);
      if (c->saved_unix_ns) m.set_saved_unix_ns(*c->saved_unix_ns);
      m.set_load_error(c->load_error);
    }
    if (const auto& x = status_->slam) {
      v1::SlamStatus& m = *s.mutable_slam();
      m.set_state(x->state);
      m.set_frames(x->frames);
      m.set_frames_tracked(x->frames_tracked);
      m.set_frames_dropped(x->frames_dropped);
      m.set_keyframes(x->keyframes);
      m.set_map_points(x->map_points);
      m.set_maps(x->maps);
      m.set_tracking_losses(x->tracking_losses);
      m.set_images_skipped(x->images_skipped);
    }
    if (status_->recording) fill(*s.mutable_recording(), *status_->recording);
  }
  if (last_fix_) {
    s.set_fix_quality(static_cast<v1::GnssQuality>(static_cast<int>(last_fix_->quality)));
    s.set_fix_mode(static_cast<std::uint32_t>(last_fix_->mode));
  }
  s.set_client_sent(link.frames_sent());
  s.set_client_dropped(link.frames_dropped());
  const PoseStatusCounters n = counters_ ? counters_() : PoseStatusCounters{};
  s.set_clients(n.clients);
  s.set_published(n.published);
  s.set_publish_dropped(n.publish_dropped);
  return make_frame(e);
}

void PoseProtocol::broadcast(v1::Stream stream, const Frame& f, std::optional<TimestampNs> pose_t) {
  std::vector<PoseSession*> targets;
  for (PoseSession* c : sessions_)
    if (c->wants(stream)) targets.push_back(c);
  for (PoseSession* c : targets)
    if (!pose_t || c->pose_due(stream, *pose_t)) c->link().send(f);
}

void PoseProtocol::set_origin(const Geodetic& origin, std::uint64_t sequence) {
  origin_ = origin;
  world_.emplace(origin);
  v1::Envelope e;
  e.set_sequence(sequence);
  *e.mutable_origin()->mutable_origin() = proto::to_message(origin);
  const Frame f = make_frame(e);
  // Subscribers of poses, and those of camera poses or keyframes only.
  std::vector<PoseSession*> targets;
  for (PoseSession* c : sessions_)
    if (c->wants(v1::STREAM_POSE) || c->wants(v1::STREAM_CAMERA_POSE) ||
        c->wants(v1::STREAM_KEYFRAME))
      targets.push_back(c);
  for (PoseSession* c : targets) c->link().send(f);
}

void PoseProtocol::publish(const PoseEstimate& p, std::uint64_t sequence) {
  if (!world_) return;  // (the publisher drops and counts poses before the origin)
  const GnssQuality q = last_fix_ ? last_fix_->quality : GnssQuality::kInvalid;
  v1::Envelope e;
  e.set_sequence(sequence);
  v1::Stream stream;
  if (p.source == PoseSource::kKeyframe) {
    *e.mutable_keyframe() = proto::to_keyframe_message(p, *world_, utc_minus_host_);
    stream = v1::STREAM_KEYFRAME;
  } else {
    *e.mutable_pose() = proto::to_message(p, *world_, utc_minus_host_, q);
    stream = p.frame == PoseFrame::kCamera ? v1::STREAM_CAMERA_POSE : v1::STREAM_POSE;
  }
  broadcast(stream, make_frame(e),
            stream == v1::STREAM_KEYFRAME ? std::nullopt : std::optional<TimestampNs>(p.t_ns));
}

void PoseProtocol::publish(const GnssFix& f, std::uint64_t sequence) {
  if (f.utc_unix_ns) utc_minus_host_ = *f.utc_unix_ns - f.t_ns;
  last_fix_ = f;
  v1::Envelope e;
  e.set_sequence(sequence);
  *e.mutable_gnss_fix() = proto::to_message(f);
  broadcast(v1::STREAM_GNSS, make_frame(e));
}

void PoseProtocol::publish(const CameraCalibration& calibration, const std::string& camera_name,
                           std::uint64_t sequence) {
  v1::Envelope e;
  e.set_sequence(sequence);
  *e.mutable_calibration() = proto::to_message(calibration, camera_name);
  calibration_frame_ = make_frame(e);
  broadcast(v1::STREAM_CALIBRATION, *calibration_frame_);
}

PoseProtocol::Clock::time_point PoseProtocol::on_timer(Clock::time_point now) {
  const auto period = [this] {
    return duration_of_seconds(status_period_s_ > 0 ? status_period_s_ : 1.0);
  };
  if (!next_status_) next_status_ = now + period();
  if (now >= *next_status_) {
    std::vector<PoseSession*> targets;
    for (PoseSession* c : sessions_)
      if (c->wants(v1::STREAM_STATUS)) targets.push_back(c);
    for (PoseSession* c : targets) c->link().send(status_frame(c->link()));
    next_status_ = Clock::now() + period();
  }
  return *next_status_;
}

}  // namespace geoposed::service
