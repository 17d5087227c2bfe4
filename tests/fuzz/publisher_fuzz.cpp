// Fuzz harness: what an untrusted local client sends to the pose socket, through the
// server's side of the geoposed.v1 protocol without a socket: a PoseProtocol session
// (pose_protocol.hpp: the publisher's framing with its 64 KiB client bound, Envelope
// parsing, Subscribe / StatusRequest / RecordRequest handling) answering on a recording
// Link, then the fan-out of an origin, a pose, a fix, a calibration and a Status to
// whatever the client subscribed to. The gpsd endpoint's session is the `gpsd`
// harness; the transport under both (recv -> on_input, an exception closes that client)
// parses nothing and is tested end to end (FaultProcess.HostileClientsDoNotDisturbAWellBehavedOne,
// PublisherHostileInput).
//
// Input layout: byte 0's low 7 bits choose the read size (1-128 bytes: a socket delivers
// any split); the rest is the client's byte stream. Invariants: nothing throws (the
// transport would close the client, but a throw here is a bug); the first frame sent is
// the Hello; every frame sent is one whole Envelope; the session takes exactly the
// envelopes a FrameDecoder with the same bound takes from the whole stream (split
// invariance) and is closed, as an error, exactly when that decoder fails; every
// RecordRequest gets one RecordReply with its id, every StatusRequest a Status.

#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <google/protobuf/stubs/logging.h>

#include "../daemon/service/recording_link.hpp"  // the unit tests' socketless Link
#include "fuzz_target.hpp"
#include "geoposed/proto/framing.hpp"
#include "geoposed/service/pose_protocol.hpp"

using namespace geoposed;
using namespace geoposed::service;

namespace {

/// The envelopes of `frames` (each must be exactly one whole frame).
std::vector<v1::Envelope> decode_sent(const std::vector<std::string>& frames) {
  std::vector<v1::Envelope> out;
  for (const std::string& f : frames) {
    proto::FrameDecoder d;
    d.feed(f);
    v1::Envelope e;
    FUZZ_CHECK(d.next(e) == proto::FrameDecoder::Result::kFrame);
    FUZZ_CHECK(d.buffered() == 0);
    out.push_back(std::move(e));
  }
  return out;
}

PoseProtocol& protocol() {
  static PoseProtocol p("fuzz", 1.0, [] { return PoseStatusCounters{7, 0, 1}; });
  static bool once = [] {
    // protobuf logs every string field that is not UTF-8 (a client's bytes) to stderr:
    // noise, and a write per input; what the harness checks is the session's behaviour.
    google::protobuf::SetLogHandler(nullptr);
    p.set_origin({47.07, 15.44, 350.0}, 1);
    StatusReport s;
    s.state = "tracking";
    s.sensors.push_back({"imu0", 200.0, 1000, 0, 0});
    s.recording = RecordingReport{};
    p.set_status(s);
    // Answers at once, as run's recorder may: ok for a start with a directory.
    p.set_record_handler([](RecordCommand c, std::uint64_t session, std::uint64_t request) {
      RecordOutcome o;
      o.ok = c.action == RecordCommand::Action::kStop || !c.directory.empty();
      if (!o.ok) o.error = "no directory";
      RecordingReport r;
      r.active = c.action == RecordCommand::Action::kStart && o.ok;
      r.directory = c.directory;
      r.streams.push_back({"imu0", 3, 3, 0});
      o.recording = r;
      protocol().reply(session, request, o);
    });
    return true;
  }();
  (void)once;
  return p;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static TimestampNs t = 1'000'000'000;
  if (size == 0) return 0;
  PoseProtocol& p = protocol();
  const std::size_t chunk = 1 + (data[0] & 0x7f);
  const std::string_view bytes(reinterpret_cast<const char*>(data + 1), size - 1);

  // What the same framing takes from the whole stream at once.
  proto::FrameDecoder reference(kMaxClientFrameBytes);
  reference.feed(bytes);
  int envelopes = 0, status_requests = 0;
  std::vector<std::uint64_t> record_ids;
  bool broken = false;
  for (v1::Envelope e;;) {
    const auto r = reference.next(e);
    if (r == proto::FrameDecoder::Result::kNeedMore) break;
    if (r == proto::FrameDecoder::Result::kError) {
      broken = true;
      break;
    }
    ++envelopes;
    if (e.has_status_request()) ++status_requests;
    if (e.has_record_request()) record_ids.push_back(e.record_request().request_id());
  }

  testing::RecordingLink link;
  const std::unique_ptr<Session> session = testing::open_and_feed(p, link, bytes, chunk);

  FUZZ_CHECK(link.requests == envelopes);
  FUZZ_CHECK(link.is_open() == !broken);
  if (!link.is_open())
    FUZZ_CHECK(link.closed_for_error && link.closed_why.rfind("protocol error: ", 0) == 0);
  const std::vector<v1::Envelope> sent = decode_sent(link.frames);
  FUZZ_CHECK(!sent.empty() && sent[0].has_hello());
  int statuses = 0;
  std::vector<std::uint64_t> reply_ids;
  for (const v1::Envelope& e : sent) {
    if (e.has_status()) ++statuses;
    if (e.has_record_reply()) reply_ids.push_back(e.record_reply().request_id());
  }
  FUZZ_CHECK(statuses == status_requests);
  FUZZ_CHECK(reply_ids == record_ids);

  // The fan-out to what the client subscribed to.
  link.frames.clear();
  t += 1'000'000'000;
  PoseEstimate pose;
  pose.t_ns = t;
  pose.initialised = true;
  pose.p_WX = Eigen::Vector3d(12.5, -3.25, 1.0);
  pose.covariance = Eigen::Matrix<double, 6, 6>::Identity() * 0.04;
  p.publish(pose, 2);
  GnssFix fix;
  fix.t_ns = t;
  fix.mode = GnssFixMode::k3D;
  fix.quality = GnssQuality::kDgps;
  fix.utc_unix_ns = 1'700'000'000'000'000'000LL + t;
  p.publish(fix, 3);
  CameraCalibration cal;
  cal.width = 640;
  cal.height = 480;
  p.publish(cal, "cam0", 4);
  p.on_timer(PoseProtocol::Clock::now() + std::chrono::hours(1));
  (void)decode_sent(link.frames);
  if (link.is_open()) link.close("fuzz input done", false);
  FUZZ_CHECK(p.subscribed() == 0);
  return 0;
}
