// PoseProtocol without sockets: each session talks to a RecordingLink. Hello, the
// latched origin and calibration, per-subscription rate bounds, Status with the
// publisher's counters, DropNotice, malformed input, the status timer, RecordRequest
// (refused without a recorder, handed to it with the asking session, replied to that one).

#include "geoposed/service/pose_protocol.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "geoposed/proto/framing.hpp"
#include "recording_link.hpp"

namespace geoposed::service {
namespace {

using testing::RecordingLink;

struct TestClient {
  RecordingLink link;
  std::unique_ptr<Session> session;
  explicit TestClient(PoseProtocol& p) : session(p.open(link)) {
    link.attach(session.get());
    session->greet();
  }
  /// Every envelope received so far, then forgets them.
  std::vector<v1::Envelope> take() {
    std::vector<v1::Envelope> out;
    for (const auto& f : link.frames) {
      proto::FrameDecoder d;
      d.feed(f);
      v1::Envelope e;
      EXPECT_EQ(d.next(e), proto::FrameDecoder::Result::kFrame) << "a frame that does not decode";
      EXPECT_EQ(d.buffered(), 0u) << "one frame per send";
      out.push_back(e);
    }
    link.frames.clear();
    return out;
  }
  void send(const v1::Envelope& e) { session->on_input(proto::encode_frame(e)); }
  void subscribe(std::vector<v1::Stream> streams, double max_rate_hz = 0) {
    v1::Envelope e;
    for (auto s : streams) e.mutable_subscribe()->add_streams(s);
    e.mutable_subscribe()->set_max_rate_hz(max_rate_hz);
    send(e);
  }
};

PoseEstimate pose(int i) {
  PoseEstimate e;
  e.t_ns = 1'000'000'000LL + i * 5'000'000LL;  // 200 Hz
  e.p_WX = Eigen::Vector3d(i, 0, 0);
  return e;
}

PoseStatusCounters fixed_counters() { return {7, 2, 3}; }

TEST(PoseProtocol, HelloCarriesTheCapabilitiesAndTheOriginOnceKnown) {
  PoseProtocol p("9.9", 1.0, fixed_counters);
  TestClient before(p);
  auto e = before.take();
  ASSERT_EQ(e.size(), 1u);
  ASSERT_TRUE(e[0].has_hello());
  EXPECT_EQ(e[0].hello().software_version(), "9.9");
  EXPECT_EQ(e[0].hello().protocol_major(), proto::kProtocolMajor);
  EXPECT_EQ(e[0].hello().capabilities_size(), 6);
  EXPECT_FALSE(e[0].hello().has_origin());
  p.set_origin({47.0, 15.0, 300.0}, 1);
  TestClient after(p);
  e = after.take();
  ASSERT_TRUE(e.at(0).hello().has_origin());
  EXPECT_EQ(e[0].hello().origin().latitude_deg(), 47.0);
}

TEST(PoseProtocol, SubscribersGetTheLatchedOriginAndCalibrationThenTheirStreams) {
  PoseProtocol p("0", 1.0, fixed_counters);
  p.set_origin({1, 2, 3}, 1);
  CameraCalibration cal;
  cal.fu = 500;
  p.publish(cal, "cam0", 2);
  TestClient c(p), other(p);
  c.take();
  other.take();
  c.subscribe({v1::STREAM_POSE, v1::STREAM_CALIBRATION});
  EXPECT_EQ(p.subscribed(), 1u);
  EXPECT_TRUE(c.session->active());
  EXPECT_FALSE(other.session->active());
  auto e = c.take();
  ASSERT_EQ(e.size(), 2u);
  EXPECT_TRUE(e[0].has_origin());
  ASSERT_TRUE(e[1].has_calibration());
  EXPECT_EQ(e[1].calibration().fu(), 500.0);
  EXPECT_EQ(e[1].sequence(), 2u);
  p.publish(pose(0), 3);
  p.publish(GnssFix{}, 4);  // not subscribed
  e = c.take();
  ASSERT_EQ(e.size(), 1u);
  ASSERT_TRUE(e[0].has_pose());
  EXPECT_EQ(e[0].sequence(), 3u);
  EXPECT_EQ(e[0].pose().t_ns(), pose(0).t_ns);
  EXPECT_TRUE(other.take().empty());
  // A keyframe goes to keyframe subscribers only.
  PoseEstimate kf = pose(1);
  kf.source = PoseSource::kKeyframe;
  kf.keyframe_id = 5;
  p.publish(kf, 5);
  EXPECT_TRUE(c.take().empty());
}

TEST(PoseProtocol, MaxRateDecimatesEachPoseStreamByPoseTime) {
  PoseProtocol p("0", 1.0, fixed_counters);
  p.set_origin({0, 0, 0}, 1);
  TestClient c(p);
  c.subscribe({v1::STREAM_POSE, v1::STREAM_CAMERA_POSE}, 20.0);  // every 10th of 200 Hz
  c.take();
  for (int i = 0; i < 100; ++i) {
    p.publish(pose(i), 0);
    PoseEstimate cam = pose(i);
    cam.frame = PoseFrame::kCamera;
    p.publish(cam, 0);
  }
  int body = 0, camera = 0;
  for (const auto& e : c.take()) {
    ASSERT_TRUE(e.has_pose());
    (e.pose().frame() == v1::FRAME_CAMERA ? camera : body)++;
  }
  EXPECT_EQ(body, 10);
  EXPECT_EQ(camera, 10);  // its own bound, not shared with the body poses
}

TEST(PoseProtocol, StatusCarriesThePipelineStateAndThePublisherCounters) {
  PoseProtocol p("0", 1.0, fixed_counters);
  StatusReport r;
  r.state = "tracking";
  r.filter_initialised = true;
  r.sensors.push_back({"imu0", 200.0, 1000, 1, 0});
  p.set_status(r);
  TestClient c(p);
  c.link.dropped = 4;
  v1::Envelope req;
  req.mutable_status_request();
  c.send(req);
  const auto e = c.take();
  ASSERT_EQ(e.size(), 2u);  // hello, status
  ASSERT_TRUE(e[1].has_status());
  const v1::Status& s = e[1].status();
  EXPECT_EQ(s.state(), "tracking");
  EXPECT_TRUE(s.filter_initialised());
  ASSERT_EQ(s.sensors_size(), 1);
  EXPECT_EQ(s.sensors(0).samples(), 1000u);
  EXPECT_EQ(s.published(), 7u);
  EXPECT_EQ(s.publish_dropped(), 2u);
  EXPECT_EQ(s.clients(), 3u);
  EXPECT_EQ(s.client_sent(), 1u);  // the hello
  EXPECT_EQ(s.client_dropped(), 4u);
}

TEST(PoseProtocol, StatusCarriesSlamsStateAndItsDroppedFrames) {
  PoseProtocol p("0", 1.0, fixed_counters);
  StatusReport r;
  r.state = "tracking";
  SlamReport slam;
  slam.state = "lost";
  slam.frames = 50;
  slam.frames_tracked = 40;
  slam.frames_dropped = 9;
  slam.keyframes = 6;
  slam.map_points = 300;
  slam.maps = 2;
  slam.tracking_losses = 1;
  slam.images_skipped = 3;
  r.slam = slam;
  p.set_status(r);
  TestClient c(p);
  v1::Envelope req;
  req.mutable_status_request();
  c.send(req);
  const auto e = c.take();
  ASSERT_EQ(e.size(), 2u);  // hello, status
  ASSERT_TRUE(e[1].status().has_slam());
  const v1::SlamStatus& m = e[1].status().slam();
  EXPECT_EQ(m.state(), "lost");
  EXPECT_EQ(m.frames(), 50u);
  EXPECT_EQ(m.frames_tracked(), 40u);
  EXPECT_EQ(m.frames_dropped(), 9u);
  EXPECT_EQ(m.keyframes(), 6u);
  EXPECT_EQ(m.map_points(), 300u);
  EXPECT_EQ(m.maps(), 2u);
  EXPECT_EQ(m.tracking_losses(), 1u);
  EXPECT_EQ(m.images_skipped(), 3u);

  p.set_status(StatusReport{});  // no SLAM: no section
  c.send(req);
  const auto e2 = c.take();
  ASSERT_EQ(e2.size(), 1u);
  EXPECT_FALSE(e2[0].status().has_slam());
}

TEST(PoseProtocol, TheTimerSendsStatusToStatusSubscribersWhenDue) {
  PoseProtocol p("0", 2.0, fixed_counters);
  TestClient status(p), poses(p);
  status.subscribe({v1::STREAM_STATUS});
  poses.subscribe({v1::STREAM_POSE});
  status.take();
  poses.take();
  const auto t0 = PoseProtocol::Clock::now();
  const auto due = p.on_timer(t0);  // the first call only schedules
  EXPECT_EQ(due, t0 + std::chrono::seconds(2));
  EXPECT_TRUE(status.take().empty());
  EXPECT_EQ(p.on_timer(due - std::chrono::milliseconds(1)), due);
  EXPECT_TRUE(status.take().empty());
  EXPECT_GT(p.on_timer(due), due);
  const auto e = status.take();
  ASSERT_EQ(e.size(), 1u);
  EXPECT_TRUE(e[0].has_status());
  EXPECT_TRUE(poses.take().empty());
}

TEST(PoseProtocol, DropNoticeSaysHowManyAndMalformedInputClosesForAnError) {
  PoseProtocol p("0", 1.0, fixed_counters);
  TestClient c(p);
  const Frame notice = c.session->drop_notice(3, 10);
  ASSERT_TRUE(notice);
  proto::FrameDecoder d;
  d.feed(*notice);
  v1::Envelope e;
  ASSERT_EQ(d.next(e), proto::FrameDecoder::Result::kFrame);
  EXPECT_EQ(e.drop_notice().dropped(), 3u);
  EXPECT_EQ(e.drop_notice().dropped_total(), 10u);

  c.subscribe({v1::STREAM_POSE});
  EXPECT_EQ(p.subscribed(), 1u);
  c.session->on_input("GET / HTTP/1.1\r\n\r\n");
  EXPECT_FALSE(c.link.is_open());
  EXPECT_TRUE(c.link.closed_for_error);
  EXPECT_EQ(c.link.closed_why.rfind("protocol error: ", 0), 0u) << c.link.closed_why;
  EXPECT_EQ(p.subscribed(), 0u);  // counted out on close
  p.set_origin({0, 0, 0}, 1);
  p.publish(pose(0), 2);  // no longer in the broadcast
  EXPECT_EQ(c.link.frames.size(), 1u);  // the hello only
}

v1::Envelope record_request(v1::RecordRequest::Action action, std::uint64_t id,
                            const std::string& dir = "") {
  v1::Envelope e;
  e.mutable_record_request()->set_action(action);
  e.mutable_record_request()->set_request_id(id);
  e.mutable_record_request()->set_directory(dir);
  return e;
}

TEST(PoseProtocol, RecordRequestsWithoutARecorderAreRefusedWithAReply) {
  PoseProtocol p("0", 1.0, fixed_counters);  // replay: no record handler
  TestClient c(p);
  c.take();
  c.send(record_request(v1::RecordRequest::ACTION_START, 7, "/tmp/x"));
  const auto e = c.take();
  ASSERT_EQ(e.size(), 1u);
  ASSERT_TRUE(e[0].has_record_reply());
  EXPECT_EQ(e[0].record_reply().request_id(), 7u);
  EXPECT_FALSE(e[0].record_reply().ok());
  EXPECT_NE(e[0].record_reply().error().find("does not record"), std::string::npos);
  EXPECT_EQ(e[0].sequence(), 0u);  // per-connection
  EXPECT_TRUE(c.link.is_open());
}

TEST(PoseProtocol, RecordRequestsGoToTheHandlerAndRepliesToTheClientThatAsked) {
  PoseProtocol p("0", 1.0, fixed_counters);
  StatusReport st;
  st.recording = RecordingReport{};  // none yet
  p.set_status(st);
  struct Asked {
    RecordCommand command;
    std::uint64_t session, request;
  };
  std::vector<Asked> asked;
  p.set_record_handler([&](RecordCommand c, std::uint64_t s, std::uint64_t r) {
    asked.push_back({std::move(c), s, r});
  });
  TestClient a(p), b(p);
  a.take();
  b.take();
  a.send(record_request(v1::RecordRequest::ACTION_START, 1, "/data/walk"));
  b.send(record_request(v1::RecordRequest::ACTION_STOP, 2));
  b.send(record_request(v1::RecordRequest::ACTION_UNSPECIFIED, 3));  // refused at once
  ASSERT_EQ(asked.size(), 2u);
  EXPECT_EQ(asked[0].command.action, RecordCommand::Action::kStart);
  EXPECT_EQ(asked[0].command.directory, "/data/walk");
  EXPECT_EQ(asked[1].command.action, RecordCommand::Action::kStop);
  EXPECT_NE(asked[0].session, asked[1].session);
  auto eb = b.take();
  ASSERT_EQ(eb.size(), 1u);
  EXPECT_FALSE(eb[0].record_reply().ok());
  EXPECT_EQ(eb[0].record_reply().request_id(), 3u);
  EXPECT_NE(eb[0].record_reply().error().find("RecordRequest.action"), std::string::npos);

  RecordOutcome ok;
  ok.ok = true;
  ok.recording = RecordingReport{};
  ok.recording->active = true;
  ok.recording->directory = "/data/walk";
  ok.recording->streams.push_back({"imu0", 10, 12, 2});
  p.reply(asked[0].session, asked[0].request, ok);
  const auto ea = a.take();
  ASSERT_EQ(ea.size(), 1u);
  const v1::RecordReply& r = ea[0].record_reply();
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(r.request_id(), 1u);
  EXPECT_TRUE(r.recording().active());
  EXPECT_EQ(r.recording().directory(), "/data/walk");
  ASSERT_EQ(r.recording().streams_size(), 1);
  EXPECT_EQ(r.recording().streams(0).dropped(), 2u);
  EXPECT_TRUE(b.take().empty());  // only the client that asked
  v1::Envelope req;  // the status follows the reply at once
  req.mutable_status_request();
  b.send(req);
  const auto sb = b.take();
  ASSERT_EQ(sb.size(), 1u);
  EXPECT_TRUE(sb[0].status().recording().active());
  EXPECT_EQ(sb[0].status().recording().directory(), "/data/walk");

  b.link.close("gone", false);  // a reply for a client that left goes nowhere
  p.reply(asked[1].session, asked[1].request, ok);
  EXPECT_TRUE(a.take().empty());
}

TEST(PoseProtocol, StatusCarriesTheRecording) {
  PoseProtocol p("0", 1.0, fixed_counters);
  StatusReport st;
  st.recording = RecordingReport{};
  st.recording->directory = "/data/walk";
  st.recording->error = "/data/walk/imu0/data.csv: write failed: No space left on device";
  st.recording->stopped_by = "write error";
  p.set_status(st);
  TestClient c(p);
  c.take();
  v1::Envelope req;
  req.mutable_status_request();
  c.send(req);
  const auto e = c.take();
  ASSERT_EQ(e.size(), 1u);
  ASSERT_TRUE(e[0].status().has_recording());
  EXPECT_FALSE(e[0].status().recording().active());
  EXPECT_EQ(e[0].status().recording().stopped_by(), "write error");
  EXPECT_NE(e[0].status().recording().error().find("No space left"), std::string::npos);
  p.set_status(StatusReport{});  // replay: no recorder, no recording in Status
  c.send(req);
  EXPECT_FALSE(c.take()[0].status().has_recording());
}

TEST(PoseProtocol, LastWordsAreAGoodbyeWithTheReason) {
  PoseProtocol p("0", 1.0, fixed_counters);
  proto::FrameDecoder d;
  d.feed(*p.last_words("too many clients"));
  v1::Envelope e;
  ASSERT_EQ(d.next(e), proto::FrameDecoder::Result::kFrame);
  EXPECT_EQ(e.goodbye().reason(), "too many clients");
  EXPECT_EQ(p.activity(), "a subscription");
}

}  // namespace
}  // namespace geoposed::service
