// app::ServiceRecorder, the recorder of `geoposed run`, without devices or sockets: requests
// answered once each (start, already recording, stop, not recording, a directory holding a
// session, no directory configured), offered samples written and counted (camera frames
// with their images), nothing taken
// while no recording runs, record.max_duration_s, record.start, and a write error that
// ends the recording (kept in report() with the file named) while the recorder goes on.
// Waits are on the reply or the report, each with a bound.

#include "geoposed/app/service_recorder.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <future>
#include <iostream>
#include <mutex>
#include <thread>

#include <opencv2/core/mat.hpp>

#include "geoposed/core/session_reader.hpp"
#include "temp_dir.hpp"

namespace geoposed::app {
namespace {

using service::RecordCommand;
using service::RecordingReport;
using service::RecordOutcome;
namespace fs = std::filesystem;

ServiceRecorderOptions options(const std::string& directory = "") {
  ServiceRecorderOptions o;
  o.config.given = true;
  o.config.directory = directory;
  o.config_file = "g.yaml";
  o.metadata = [] {
    SessionMetadata m;
    m.origin = Geodetic{47.0, 15.0, 300.0};
    m.calibration.imu0 = ImuNoiseModel{};
    return m;
  };
  o.devices = "imu0";
  o.sync = false;
  o.refresh = std::chrono::milliseconds(20);
  return o;
}

/// Sends one request and waits (up to 10 s) for its reply.
RecordOutcome ask(ServiceRecorder& r, RecordCommand::Action action, const std::string& dir = "") {
  std::promise<RecordOutcome> done;
  auto reply = done.get_future();
  RecordCommand c;
  c.action = action;
  c.directory = dir;
  r.request(c, [&done](RecordOutcome o) { done.set_value(std::move(o)); });
  if (reply.wait_for(std::chrono::seconds(10)) != std::future_status::ready) {
    ADD_FAILURE() << "no reply within 10 s";
    return {};
  }
  return reply.get();
}

/// Waits up to 10 s for `done(report)`.
RecordingReport wait_report(ServiceRecorder& r,
                            const std::function<bool(const RecordingReport&)>& done) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  RecordingReport rep = r.report();
  while (!done(rep) && std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    rep = r.report();
  }
  return rep;
}

ImuSample imu(int i) {
  ImuSample s;
  s.t_ns = 1'000'000'000 + i * 5'000'000LL;
  s.a_B = Eigen::Vector3d(0, 0, 9.81);
  return s;
}

std::uint64_t rows(const RecordingReport& r, const std::string& stream) {
  for (const auto& s : r.streams)
    if (s.name == stream) return s.rows;
  return 0;
}

TEST(ServiceRecorder, StartsAndStopsOnRequestAndRecordsWhatIsOfferedMeanwhile) {
  testing::TempDir dir;
  ServiceRecorder r(options());
  r.start();
  EXPECT_FALSE(r.recording());
  r.offer(imu(0));  // nothing runs: not taken
  RecordOutcome o = ask(r, RecordCommand::Action::kStop);
  EXPECT_FALSE(o.ok);
  EXPECT_EQ(o.error, "not recording");
  o = ask(r, RecordCommand::Action::kStart);  // no directory given, none configured
  EXPECT_FALSE(o.ok);
  EXPECT_NE(o.error.find("set record.directory in g.yaml"), std::string::npos) << o.error;
  o = ask(r, RecordCommand::Action::kStart, "relative/dir");
  EXPECT_FALSE(o.ok);
  EXPECT_EQ(o.error, "relative/dir: not an absolute path");

  o = ask(r, RecordCommand::Action::kStart, "/proc/geoposed-cannot-be-made");
  EXPECT_FALSE(o.ok);
  EXPECT_NE(o.error.find("/proc/geoposed-cannot-be-made"), std::string::npos) << o.error;
  std::cerr << "a directory that cannot be made: " << o.error << "\n";

  const fs::path out = dir / "walk";
  o = ask(r, RecordCommand::Action::kStart, out.string());
  ASSERT_TRUE(o.ok) << o.error;
  ASSERT_TRUE(o.recording);
  EXPECT_TRUE(o.recording->active);
  EXPECT_EQ(o.recording->directory, out.string());
  EXPECT_TRUE(r.recording());
  o = ask(r, RecordCommand::Action::kStart, (dir / "other").string());
  EXPECT_FALSE(o.ok);
  EXPECT_NE(o.error.find("already recording into " + out.string()), std::string::npos);
  for (int i = 1; i <= 100; ++i) r.offer(imu(i));
  r.offer(CameraFrame{});  // a frame without its image is not recorded (run decodes to record)
  const RecordingReport during =
      wait_report(r, [](const auto& x) { return rows(x, "imu0") == 100; });
  EXPECT_TRUE(during.active);
  EXPECT_EQ(rows(during, "imu0"), 100u);

  o = ask(r, RecordCommand::Action::kStop);
  ASSERT_TRUE(o.ok) << o.error;
  EXPECT_FALSE(o.recording->active);
  EXPECT_EQ(o.recording->stopped_by, "request");
  ASSERT_EQ(o.recording->streams.size(), 1u);
  EXPECT_EQ(o.recording->streams[0].rows, 100u);
  EXPECT_EQ(o.recording->streams[0].offered, 100u);
  EXPECT_EQ(o.recording->dropped, 0u);
  EXPECT_FALSE(r.recording());
  r.offer(imu(101));  // after the stop: not taken
  const RecordingReport after = r.report();
  EXPECT_FALSE(after.active);
  EXPECT_EQ(after.directory, out.string());
  EXPECT_EQ(rows(after, "imu0"), 100u);

  // The session reads back, with every row.
  SessionReader reader(open_session(out));
  int n = 0;
  while (reader.next()) ++n;
  EXPECT_EQ(n, 100);
  o = ask(r, RecordCommand::Action::kStart, out.string());
  EXPECT_FALSE(o.ok);
  EXPECT_EQ(o.error, (out / "session.yaml").string() + ": exists: the directory holds a session");
  r.stop();
  o = ask(r, RecordCommand::Action::kStart, (dir / "late").string());
  EXPECT_FALSE(o.ok);
  EXPECT_EQ(o.error, "the service is stopping");
}

TEST(ServiceRecorder, CameraFramesAreRecordedWithTheirImages) {
  testing::TempDir dir;
  ServiceRecorderOptions opt = options();
  opt.metadata = [] {
    SessionMetadata m;
    m.origin = Geodetic{47.0, 15.0, 300.0};
    CameraCalibration cam;
    cam.fu = cam.fv = 100;
    cam.pu = cam.pv = 8;
    cam.width = cam.height = 16;
    cam.rate_hz = 10;
    m.calibration.cam0 = cam;
    return m;
  };
  ServiceRecorder r(opt);
  r.start();
  const fs::path out = dir / "cam";
  ASSERT_TRUE(ask(r, RecordCommand::Action::kStart, out.string()).ok);
  const cv::Mat image(16, 16, CV_8UC1, cv::Scalar(128));
  for (int i = 0; i < 3; ++i)
    r.offer(CameraFrame{1'000'000'000 + i * 100'000'000LL, static_cast<std::uint64_t>(i), {}},
            image);
  const RecordOutcome o = ask(r, RecordCommand::Action::kStop);
  ASSERT_TRUE(o.ok) << o.error;
  EXPECT_EQ(o.recording->images, 3u);
  EXPECT_EQ(rows(*o.recording, "cam0"), 3u);
  std::size_t pngs = 0;
  for (const auto& e : fs::directory_iterator(out / "cam0/data"))
    pngs += e.path().extension() == ".png";
  EXPECT_EQ(pngs, 3u);
}

TEST(ServiceRecorder, RecordStartBeginsUnderTheDirectoryAndMaxDurationEndsIt) {
  testing::TempDir dir;
  ServiceRecorderOptions opt = options((dir / "recs").string());
  opt.config.start = true;
  opt.config.max_duration_s = 0.2;
  ServiceRecorder r(opt);
  r.start();
  const RecordingReport began = wait_report(r, [](const auto& x) { return x.active; });
  ASSERT_TRUE(began.active);
  EXPECT_EQ(fs::path(began.directory).parent_path(), dir / "recs");
  EXPECT_EQ(fs::path(began.directory).filename().string().size(), 16u);  // 20261224T001502Z
  const RecordingReport ended = wait_report(r, [](const auto& x) { return !x.active; });
  EXPECT_FALSE(ended.active);
  EXPECT_EQ(ended.stopped_by, "max_duration_s");
  EXPECT_GE(ended.duration_s, 0.2);
  EXPECT_TRUE(fs::exists(fs::path(ended.directory) / "session.yaml"));
}

TEST(ServiceRecorder, AWriteErrorEndsTheRecordingNotTheRecorder) {
  testing::TempDir dir;
  const fs::path out = dir / "full";
  fs::create_directories(out / "imu0");
  fs::create_symlink("/dev/full", out / "imu0/data.csv");
  ServiceRecorder r(options());
  r.start();
  ASSERT_TRUE(ask(r, RecordCommand::Action::kStart, out.string()).ok);
  for (int i = 0; i < 10; ++i) r.offer(imu(i));
  // Rows reach the file at the next flush (0.5 s): then the error ends the recording.
  const RecordingReport ended = wait_report(r, [](const auto& x) { return !x.active; });
  EXPECT_FALSE(ended.active);
  EXPECT_EQ(ended.stopped_by, "write error");
  EXPECT_NE(ended.error.find("imu0/data.csv: write failed: No space left on device"),
            std::string::npos)
      << ended.error;
  EXPECT_FALSE(r.recording());
  const RecordOutcome stop = ask(r, RecordCommand::Action::kStop);
  EXPECT_FALSE(stop.ok);
  EXPECT_NE(stop.error.find("not recording (the last recording, " + out.string()),
            std::string::npos)
      << stop.error;
  // The recorder goes on: a new recording elsewhere works.
  const RecordOutcome again = ask(r, RecordCommand::Action::kStart, (dir / "ok").string());
  EXPECT_TRUE(again.ok) << again.error;
  EXPECT_TRUE(ask(r, RecordCommand::Action::kStop).ok);
}

}  // namespace
}  // namespace geoposed::app
