// The V4L2 camera driver on a fake device (fake_v4l2.hpp): format negotiation and its
// errors, the mmap ring, timestamps, drops, bad buffers, EAGAIN, unplug and replug on the
// fake clock, and the driver's thread.

#include <gtest/gtest.h>
#include <linux/videodev2.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <iostream>
#include <mutex>
#include <opencv2/imgcodecs.hpp>

#include "fake_v4l2.hpp"
#include "geoposed/drivers/v4l2/camera.hpp"
#include "geoposed/drivers/v4l2/camera_driver.hpp"
#include "geoposed/drivers/v4l2/pixel_format.hpp"
#include "geoposed/drivers/v4l2/stream.hpp"

namespace geoposed::drivers {
namespace {

using testing::FakeV4l2;

// ---- pixel formats ----

TEST(V4l2PixelFormat, NamesAndParsing) {
  EXPECT_EQ(fourcc_name(V4L2_PIX_FMT_MJPEG), "MJPG");
  EXPECT_EQ(fourcc_name(V4L2_PIX_FMT_RGB24), "RGB3");
  EXPECT_EQ(fourcc_name(0x01020304u), "????");
  EXPECT_EQ(parse_pixel_format("mjpeg"), PixelFormat::kMjpeg);
  EXPECT_EQ(parse_pixel_format("GREY"), PixelFormat::kGrey);
  EXPECT_EQ(parse_pixel_format("yuyv"), PixelFormat::kYuyv);
  EXPECT_FALSE(parse_pixel_format("RGB3"));
  EXPECT_EQ(pixel_format_of(V4L2_PIX_FMT_YUYV), PixelFormat::kYuyv);
  EXPECT_FALSE(pixel_format_of(V4L2_PIX_FMT_RGB24));
}

TEST(V4l2PixelFormat, DecodesGreyAndYuyvWithStride) {
  const int w = 5, h = 3;
  std::vector<std::uint8_t> grey(8 * h, 0xEE);  // stride 8, padding 0xEE
  std::vector<std::uint8_t> yuyv(12 * h, 0xEE);  // stride 12 (2*5 + 2)
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      grey[y * 8 + x] = static_cast<std::uint8_t>(10 * y + x);
      yuyv[y * 12 + 2 * x] = static_cast<std::uint8_t>(10 * y + x);
      yuyv[y * 12 + 2 * x + 1] = static_cast<std::uint8_t>(x % 2 ? 200 : 50);  // V / U
    }
  cv::Mat out;
  std::string error;
  ASSERT_TRUE(decode_to_grey({PixelFormat::kGrey, w, h, 8}, grey.data(), grey.size(), out, error))
      << error;
  ASSERT_EQ(out.type(), CV_8UC1);
  EXPECT_EQ(out.cols, w);
  EXPECT_EQ(out.at<std::uint8_t>(2, 4), 24);
  ASSERT_TRUE(decode_to_grey({PixelFormat::kYuyv, w, h, 12}, yuyv.data(), yuyv.size(), out, error))
      << error;
  EXPECT_EQ(out.at<std::uint8_t>(1, 3), 13);
  EXPECT_EQ(out.at<std::uint8_t>(2, 0), 20);
  // The last row needs no padding; one byte less is short.
  EXPECT_TRUE(decode_to_grey({PixelFormat::kGrey, w, h, 8}, grey.data(), 8 * 2 + 5, out, error));
  EXPECT_FALSE(decode_to_grey({PixelFormat::kGrey, w, h, 8}, grey.data(), 8 * 2 + 4, out, error));
  EXPECT_NE(error.find("short buffer"), std::string::npos) << error;
}

TEST(V4l2PixelFormat, DecodesMjpegAndRejectsBadJpegs) {
  cv::Mat image(48, 64, CV_8UC1);
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x) image.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(x * 4);
  std::vector<std::uint8_t> jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", image, jpeg, {cv::IMWRITE_JPEG_QUALITY, 95}));
  cv::Mat out;
  std::string error;
  ASSERT_TRUE(decode_to_grey({PixelFormat::kMjpeg, 64, 48, 0}, jpeg.data(), jpeg.size(), out, error))
      << error;
  EXPECT_NEAR(out.at<std::uint8_t>(10, 40), 160, 4);
  EXPECT_FALSE(decode_to_grey({PixelFormat::kMjpeg, 32, 48, 0}, jpeg.data(), jpeg.size(), out, error));
  EXPECT_NE(error.find("JPEG is 64x48"), std::string::npos) << error;
  std::vector<std::uint8_t> garbage(500, 0x55);
  EXPECT_FALSE(decode_to_grey({PixelFormat::kMjpeg, 64, 48, 0}, garbage.data(), garbage.size(), out, error));
  EXPECT_NE(error.find("not a JPEG"), std::string::npos) << error;
  // A JPEG cut short (SOI present, no EOI) is a bad frame, decoded or only checked.
  std::vector<std::uint8_t> cut(jpeg.begin(), jpeg.begin() + 40);
  EXPECT_FALSE(decode_to_grey({PixelFormat::kMjpeg, 64, 48, 0}, cut.data(), cut.size(), out, error));
  EXPECT_NE(error.find("truncated JPEG"), std::string::npos) << error;
  EXPECT_FALSE(check_frame({PixelFormat::kMjpeg, 64, 48, 0}, cut.data(), cut.size(), error));
  // Zero padding after EOI (some UVC cameras) is accepted by both.
  std::vector<std::uint8_t> padded = jpeg;
  padded.resize(jpeg.size() + 100, 0x00);
  EXPECT_TRUE(check_frame({PixelFormat::kMjpeg, 64, 48, 0}, padded.data(), padded.size(), error))
      << error;
  EXPECT_TRUE(decode_to_grey({PixelFormat::kMjpeg, 64, 48, 0}, padded.data(), padded.size(), out,
                             error))
      << error;
}

TEST(V4l2PixelFormat, CheckingAFrameFindsWhatDecodingWouldWithoutDecoding) {
  std::vector<std::uint8_t> grey(8 * 3, 7);
  std::string error;
  EXPECT_TRUE(check_frame({PixelFormat::kGrey, 5, 3, 8}, grey.data(), 8 * 2 + 5, error));
  EXPECT_FALSE(check_frame({PixelFormat::kGrey, 5, 3, 8}, grey.data(), 8 * 2 + 4, error));
  EXPECT_NE(error.find("short buffer"), std::string::npos) << error;
  EXPECT_FALSE(check_frame({PixelFormat::kYuyv, 4, 3, 0}, grey.data(), 4 * 2 * 3 - 1, error));
  std::vector<std::uint8_t> garbage(500, 0x55);
  EXPECT_FALSE(check_frame({PixelFormat::kMjpeg, 64, 48, 0}, garbage.data(), garbage.size(), error));
  EXPECT_NE(error.find("not a JPEG"), std::string::npos) << error;
}

// ---- negotiation ----

std::string open_error(FakeV4l2& fake, V4l2StreamConfig c) {
  c.path = fake.path;
  V4l2Stream s(fake, c);
  std::string error;
  if (s.open(error)) return "";
  EXPECT_FALSE(s.is_open());
  return error;
}

TEST(V4l2Stream, NegotiatesTheFirstDecodedFormatAndTheBufferRing) {
  FakeV4l2 fake;
  fake.formats = {V4L2_PIX_FMT_RGB24, V4L2_PIX_FMT_MJPEG, V4L2_PIX_FMT_YUYV};
  fake.max_buffers = 3;
  V4l2StreamConfig c;
  c.path = fake.path;
  c.width = 320;
  c.height = 240;
  c.rate_hz = 15;
  c.buffers = 8;
  V4l2Stream s(fake, c);
  std::string error;
  ASSERT_TRUE(s.open(error)) << error;
  EXPECT_EQ(s.info().layout.format, PixelFormat::kYuyv);  // YUYV before MJPEG
  EXPECT_EQ(s.info().layout.width, 320);
  EXPECT_EQ(s.info().layout.height, 240);
  EXPECT_EQ(s.info().layout.bytes_per_line, 648u);
  EXPECT_EQ(s.info().buffers, 3u);
  EXPECT_NEAR(s.info().rate_hz, 15, 1e-3);
  EXPECT_EQ(fake.period_ns, 66'666'666);
  EXPECT_FALSE(s.info().exposure_s);
  EXPECT_NE(s.info().describe().find("320x240 YUYV @ 15 Hz, 3 buffers"), std::string::npos)
      << s.info().describe();
  s.close();
  EXPECT_EQ(fake.munmaps, 3u);
  EXPECT_EQ(fake.closes, 1u);
}

TEST(V4l2Stream, ErrorsNameTheDeviceAndTheProblem) {
  {
    FakeV4l2 fake;
    fake.formats = {V4L2_PIX_FMT_RGB24, V4L2_PIX_FMT_NV12};
    const std::string e = open_error(fake, {});
    EXPECT_NE(e.find("/dev/video0: the device offers RGB3, NV12; geoposed decodes GREY, YUYV and MJPG"),
              std::string::npos) << e;
  }
  {
    FakeV4l2 fake;
    V4l2StreamConfig c;
    c.format = PixelFormat::kMjpeg;
    const std::string e = open_error(fake, c);
    EXPECT_NE(e.find("offers GREY, not MJPG"), std::string::npos) << e;
  }
  {
    FakeV4l2 fake;
    fake.forced_format = V4L2_PIX_FMT_RGB24;
    const std::string e = open_error(fake, {});
    EXPECT_NE(e.find("asked for GREY, the driver set RGB3"), std::string::npos) << e;
    EXPECT_EQ(fake.closes, 1u);  // closed on failure
  }
  {
    FakeV4l2 fake;
    fake.fixed_size = true;
    V4l2StreamConfig c;
    c.width = 640;
    c.height = 480;
    const std::string e = open_error(fake, c);
    EXPECT_NE(e.find("asked for 640x480, the driver set 64x48"), std::string::npos) << e;
  }
  {
    FakeV4l2 fake;
    fake.caps = V4L2_CAP_VIDEO_CAPTURE_MPLANE | V4L2_CAP_STREAMING;
    const std::string e = open_error(fake, {});
    EXPECT_NE(e.find("multi-planar capture is not supported"), std::string::npos) << e;
  }
  {
    FakeV4l2 fake;
    fake.caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_READWRITE;
    const std::string e = open_error(fake, {});
    EXPECT_NE(e.find("no streaming I/O"), std::string::npos) << e;
  }
  {
    FakeV4l2 fake;
    fake.path = "/dev/video3";
    V4l2StreamConfig c;
    c.path = "/dev/video0";
    V4l2Stream s(fake, c);
    std::string e;
    EXPECT_FALSE(s.open(e));
    EXPECT_NE(e.find("/dev/video0: No such file or directory"), std::string::npos) << e;
  }
}

// ---- frames ----

struct Collector {
  std::vector<CameraFrameOut> frames;
  V4l2Camera::FrameCallback callback() {
    return [this](const CameraFrameOut& f) { frames.push_back(f); };
  }
};

/// Steps `camera` until `done` or `max_steps`, sleeping out backoffs on the fake clock.
template <typename Done>
void run(V4l2Camera& camera, FakeV4l2& fake, Done done, int max_steps = 1'000'000) {
  for (int i = 0; i < max_steps && !done(); ++i)
    if (const auto until = camera.step()) fake.now_ns = std::max(fake.now_ns, *until);
}

V4l2CameraConfig config_for(const FakeV4l2& fake) {
  V4l2CameraConfig c;
  c.stream.path = fake.path;
  return c;
}

V4l2Camera::StateCallback quiet() {
  return [](V4l2Camera::State, const std::string&) {};
}

TEST(V4l2Camera, MovesStampsToMidExposure) {
  for (const std::uint32_t src : {V4L2_BUF_FLAG_TSTAMP_SRC_SOE, V4L2_BUF_FLAG_TSTAMP_SRC_EOF}) {
    FakeV4l2 fake;
    fake.timestamp_flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | src;
    fake.exposure_100us = 80;  // 8 ms
    Collector got;
    V4l2Camera camera(fake, config_for(fake), [&] { return fake.clock(); }, got.callback(), quiet());
    run(camera, fake, [&] { return got.frames.size() >= 5; });
    ASSERT_EQ(got.frames.size(), 5u);
    ASSERT_TRUE(camera.info().exposure_s);
    EXPECT_DOUBLE_EQ(*camera.info().exposure_s, 0.008);
    const DurationNs shift = src == V4L2_BUF_FLAG_TSTAMP_SRC_SOE ? 4'000'000 : -4'000'000;
    for (const CameraFrameOut& f : got.frames)
      EXPECT_EQ(f.capture.t_ns, fake.stamp_of.at(f.index) + shift);
  }
}

TEST(V4l2Camera, FollowsAChangingExposure) {
  FakeV4l2 fake;  // SOE stamps
  fake.exposure_100us = 100;  // 10 ms
  Collector got;
  V4l2Camera camera(fake, config_for(fake), [&] { return fake.clock(); }, got.callback(), quiet());
  run(camera, fake, [&] { return got.frames.size() >= 3; });
  fake.exposure_100us = 20;  // auto exposure: 2 ms
  run(camera, fake, [&] { return got.frames.size() >= 80; });  // well over a second
  EXPECT_EQ(got.frames.front().capture.t_ns, fake.stamp_of.at(0) + 5'000'000);
  EXPECT_EQ(got.frames.back().capture.t_ns, fake.stamp_of.at(got.frames.back().index) + 1'000'000);
  ASSERT_TRUE(camera.info().exposure_s);
  EXPECT_DOUBLE_EQ(*camera.info().exposure_s, 0.002);
}

TEST(V4l2Camera, UsesTheDequeueTimeWithoutAMonotonicStamp) {
  FakeV4l2 fake;
  fake.timestamp_flags = V4L2_BUF_FLAG_TIMESTAMP_UNKNOWN;
  Collector got;
  V4l2Camera camera(fake, config_for(fake), [&] { return fake.clock(); }, got.callback(), quiet());
  run(camera, fake, [&] { return got.frames.size() >= 3; });
  ASSERT_EQ(got.frames.size(), 3u);
  EXPECT_EQ(camera.stats().stream.host_timestamps, 3u);
  for (const CameraFrameOut& f : got.frames)  // the fake's stamps are whole microseconds
    EXPECT_NEAR(f.capture.t_ns, fake.stamp_of.at(f.index), 1000);
}

TEST(V4l2Camera, CountsDropsBadBuffersAndEagainAndDecodesEveryFormat) {
  for (const std::uint32_t format : {V4L2_PIX_FMT_GREY, V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_MJPEG}) {
    SCOPED_TRACE(fourcc_name(format));
    FakeV4l2 fake;
    fake.formats = {format};
    fake.skip_frames = {3, 7, 8};
    fake.error_frames = {5};
    fake.short_frames = {10};
    fake.eagain_frames = {2, 12};
    Collector got;
    V4l2Camera camera(fake, config_for(fake), [&] { return fake.clock(); }, got.callback(), quiet());
    run(camera, fake, [&] { return fake.exposed >= 20 && got.frames.size() >= 14; }, 10'000);
    const V4l2CameraStats st = camera.stats();
    EXPECT_EQ(st.stream.dropped, 3u);
    EXPECT_EQ(st.stream.bad_frames, 2u);
    EXPECT_EQ(st.stream.eagain, 2u);
    ASSERT_GE(got.frames.size(), 14u);
    std::set<std::uint64_t> missing = {3, 5, 7, 8, 10};
    std::uint64_t k = 0;
    for (std::size_t i = 0; i < got.frames.size(); ++i, ++k) {
      while (missing.count(k)) ++k;
      const CameraFrameOut& f = got.frames[i];
      EXPECT_EQ(f.index, i);
      EXPECT_EQ(f.capture.device_sequence, k);
      EXPECT_EQ(f.capture.image.cols, 64);
      EXPECT_EQ(f.capture.image.rows, 48);
      EXPECT_NEAR(f.capture.image.at<std::uint8_t>(20, 30), FakeV4l2::value_of(k), 3);
      EXPECT_NEAR(f.capture.image.at<std::uint8_t>(47, 63), FakeV4l2::value_of(k), 3);
    }
  }
}

// The live service only times frames: without decoding, the same frames come through with
// the same counters, and no image.
TEST(V4l2Camera, WithoutDecodingDeliversTheSameFramesWithoutImages) {
  for (const std::uint32_t format : {V4L2_PIX_FMT_GREY, V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_MJPEG}) {
    SCOPED_TRACE(fourcc_name(format));
    FakeV4l2 fake;
    fake.formats = {format};
    fake.skip_frames = {3};
    fake.error_frames = {5};
    fake.short_frames = {10};
    V4l2CameraConfig config = config_for(fake);
    config.stream.decode = false;
    Collector got;
    V4l2Camera camera(fake, config, [&] { return fake.clock(); }, got.callback(), quiet());
    run(camera, fake, [&] { return fake.exposed >= 20 && got.frames.size() >= 16; }, 10'000);
    const V4l2CameraStats st = camera.stats();
    EXPECT_EQ(st.stream.dropped, 1u);
    EXPECT_EQ(st.stream.bad_frames, 2u);  // the flagged buffer and the short one
    ASSERT_GE(got.frames.size(), 16u);
    std::set<std::uint64_t> missing = {3, 5, 10};
    std::uint64_t k = 0;
    for (std::size_t i = 0; i < got.frames.size(); ++i, ++k) {
      while (missing.count(k)) ++k;
      EXPECT_EQ(got.frames[i].capture.device_sequence, k);
      EXPECT_TRUE(got.frames[i].capture.image.empty());
      if (i > 0) {
        EXPECT_GT(got.frames[i].capture.t_ns, got.frames[i - 1].capture.t_ns);
      }
    }
  }
}

TEST(V4l2Camera, DropsFramesWhoseTimeGoesBack) {
  FakeV4l2 fake;
  Collector got;
  V4l2Camera camera(fake, config_for(fake), [&] { return fake.clock(); }, got.callback(), quiet());
  run(camera, fake, [&] { return got.frames.size() >= 2; });
  fake.next_frame_ns -= 3 * fake.period_ns;  // the next stamps go back
  run(camera, fake, [&] { return got.frames.size() >= 4; }, 1000);
  EXPECT_GE(camera.stats().stream.bad_timestamps, 2u);
  for (std::size_t i = 1; i < got.frames.size(); ++i)
    EXPECT_GT(got.frames[i].capture.t_ns, got.frames[i - 1].capture.t_ns);
}

// A frame stamped half a second ahead (a driver's bad stamp) is timed at its dequeue
// instead; the good frames after it are not lost (as the IIO driver's were, issue 16).
TEST(V4l2Camera, AStampAheadOfNowIsReplacedAndTheFramesAfterItAreKept) {
  FakeV4l2 fake;
  fake.stamp_offset[4] = 500'000'000;
  Collector got;
  V4l2Camera camera(fake, config_for(fake), [&] { return fake.clock(); }, got.callback(), quiet());
  run(camera, fake, [&] { return fake.exposed >= 12; }, 10'000);
  const V4l2CameraStats st = camera.stats();
  EXPECT_EQ(st.stream.host_timestamps, 1u);
  EXPECT_EQ(st.stream.bad_timestamps, 0u);
  ASSERT_GE(got.frames.size(), 11u);
  for (std::size_t i = 1; i < got.frames.size(); ++i) {
    EXPECT_EQ(got.frames[i].capture.device_sequence, i);
    EXPECT_GT(got.frames[i].capture.t_ns, got.frames[i - 1].capture.t_ns);
  }
}

// Issue 14's acceptance test: 10,000 frames with EAGAIN, a skipped sequence number, an
// unplug at frame 5,000 and a replug 1 s later, on the fake clock.
TEST(V4l2Camera, TenThousandFramesThroughEagainADropAndAnUnplug) {
  FakeV4l2 fake;
  fake.width = 32;
  fake.height = 24;
  for (std::uint64_t k = 10; k < 10'000; k += 97) fake.eagain_frames.insert(k);
  fake.skip_frames = {2'500};
  fake.unplug_at = 5'000;
  fake.replug_after_ns = kNanosecondsPerSecond;
  std::vector<std::pair<V4l2Camera::State, TimestampNs>> states;
  Collector got;
  V4l2Camera camera(fake, config_for(fake), [&] { return fake.clock(); }, got.callback(),
                    [&](V4l2Camera::State s, const std::string&) { states.push_back({s, fake.clock()}); });
  run(camera, fake, [&] { return fake.exposed >= 10'000; });
  ASSERT_EQ(fake.exposed, 10'000u);
  // Every delivered frame reached the queue, in order, with a strictly increasing time.
  const V4l2CameraStats st = camera.stats();
  ASSERT_EQ(got.frames.size(), 9'999u);
  for (std::size_t i = 0; i < got.frames.size(); ++i) {
    ASSERT_EQ(got.frames[i].index, i);
    if (i > 0) {
      ASSERT_GT(got.frames[i].capture.t_ns, got.frames[i - 1].capture.t_ns) << i;
    }
    const std::uint64_t k = i < 2'500 ? i : i + 1;  // the device's frame number
    ASSERT_EQ(got.frames[i].capture.t_ns, fake.stamp_of.at(k)) << i;
    ASSERT_EQ(got.frames[i].capture.image.at<std::uint8_t>(0, 0), FakeV4l2::value_of(k)) << i;
  }
  EXPECT_EQ(st.stream.dropped, 1u);  // the skipped sequence number, not the restart at 0
  EXPECT_EQ(st.stream.eagain, fake.eagain_frames.size());
  EXPECT_EQ(st.stream.bad_frames, 0u);
  EXPECT_EQ(st.disconnects, 1u);
  EXPECT_EQ(st.opens, 2u);
  EXPECT_GE(st.open_failures, 1u);
  // Reopened within 2 s of the replug, on the injected clock.
  ASSERT_TRUE(fake.unplugged_ns && fake.replugged_ns && st.last_open_ns);
  EXPECT_EQ(*fake.replugged_ns - *fake.unplugged_ns, kNanosecondsPerSecond);
  EXPECT_GE(*st.last_open_ns, *fake.replugged_ns);
  EXPECT_LE(*st.last_open_ns - *fake.replugged_ns, 2 * kNanosecondsPerSecond);
  std::cout << "reopened " << to_seconds(*st.last_open_ns - *fake.replugged_ns)
            << " s after the replug\n";
  // open, lost, cannot open (retrying), open.
  ASSERT_GE(states.size(), 4u);
  EXPECT_EQ(states[0].first, V4l2Camera::State::kOpen);
  EXPECT_EQ(states[1].first, V4l2Camera::State::kLost);
  EXPECT_EQ(states[2].first, V4l2Camera::State::kCannotOpen);
  EXPECT_EQ(states[3].first, V4l2Camera::State::kOpen);
  EXPECT_EQ(states[3].second, *st.last_open_ns);
  EXPECT_EQ(camera.state(), V4l2Camera::State::kOpen);
}

TEST(V4l2Camera, BacksOffWhileTheDeviceIsMissing) {
  FakeV4l2 fake;
  fake.path = "/dev/video9";  // never there
  V4l2CameraConfig c;
  c.stream.path = "/dev/video0";
  c.min_backoff_ns = 100'000'000;
  c.max_backoff_ns = 800'000'000;
  V4l2Camera camera(fake, c, [&] { return fake.clock(); }, {}, quiet());
  std::vector<DurationNs> waits;
  for (int i = 0; i < 7; ++i) {
    const TimestampNs before = fake.now_ns;
    const auto until = camera.step();
    ASSERT_TRUE(until);
    waits.push_back(*until - before);
    fake.now_ns = *until;
  }
  EXPECT_EQ(waits, (std::vector<DurationNs>{100'000'000, 200'000'000, 400'000'000, 800'000'000,
                                            800'000'000, 800'000'000, 800'000'000}));
  EXPECT_EQ(camera.state(), V4l2Camera::State::kCannotOpen);
  EXPECT_EQ(camera.stats().open_failures, 7u);
  // Stepping before the backoff is over does not try again.
  EXPECT_TRUE(camera.step());
  EXPECT_EQ(camera.stats().open_failures, 8u);
  EXPECT_TRUE(camera.step());
  EXPECT_EQ(camera.stats().open_failures, 8u);
}

// ---- the thread ----

TEST(V4l2CameraDriver, DeliversOnItsThreadAndStops) {
  FakeV4l2 fake;  // its clock is not CLOCK_MONOTONIC: frames are timed at dequeue
  fake.timestamp_flags = V4L2_BUF_FLAG_TIMESTAMP_UNKNOWN;
  std::mutex m;
  std::condition_variable cv;
  std::vector<TimestampNs> times;
  V4l2CameraConfig c = config_for(fake);
  c.label = "cam-test";
  V4l2CameraDriver driver(
      c,
      [&](const CameraFrameOut& f) {
        std::lock_guard lock(m);
        times.push_back(f.capture.t_ns);
        cv.notify_all();
      },
      fake);
  driver.start();
  {
    std::unique_lock lock(m);
    ASSERT_TRUE(cv.wait_for(lock, std::chrono::seconds(30), [&] { return times.size() >= 20; }));
  }
  driver.stop();
  EXPECT_EQ(driver.state(), V4l2Camera::State::kClosed);
  EXPECT_GE(driver.stats().stream.frames, 20u);
  EXPECT_EQ(fake.closes, 1u);
  for (std::size_t i = 1; i < times.size(); ++i) EXPECT_GT(times[i], times[i - 1]);
}

}  // namespace
}  // namespace geoposed::drivers
