// The V4L2 driver's per-frame CPU cost on the camera thread: decoding a 640x480 buffer
// in each format (decode_to_grey), and a whole frame through the stream (poll, DQBUF,
// decode, QBUF) on the fake device. What a camera costs the 2-core target per frame.

#include <benchmark/benchmark.h>
#include <linux/videodev2.h>

#include <opencv2/imgcodecs.hpp>

#include "fake_v4l2.hpp"
#include "geoposed/drivers/v4l2/pixel_format.hpp"
#include "geoposed/drivers/v4l2/stream.hpp"

namespace geoposed::drivers {
namespace {

constexpr int kW = 640, kH = 480;

cv::Mat scene() {
  cv::Mat m(kH, kW, CV_8UC1);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      m.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>((x * 3 + y * 5 + (x * y) % 17) & 0xff);
  return m;
}

void BM_Decode(benchmark::State& state) {
  const auto format = static_cast<PixelFormat>(state.range(0));
  const cv::Mat grey = scene();
  std::vector<std::uint8_t> bytes;
  FrameLayout layout{format, kW, kH, 0};
  if (format == PixelFormat::kGrey) {
    bytes.assign(grey.datastart, grey.dataend);
    layout.bytes_per_line = kW;
  } else if (format == PixelFormat::kYuyv) {
    bytes.resize(2 * kW * kH);
    for (int i = 0; i < kW * kH; ++i) {
      bytes[2 * i] = grey.data[i];
      bytes[2 * i + 1] = 128;
    }
    layout.bytes_per_line = 2 * kW;
  } else {
    cv::imencode(".jpg", grey, bytes, {cv::IMWRITE_JPEG_QUALITY, 90});
  }
  cv::Mat out;
  std::string error;
  for (auto _ : state) {
    if (!decode_to_grey(layout, bytes.data(), bytes.size(), out, error)) state.SkipWithError(error.c_str());
    benchmark::DoNotOptimize(out.data);
  }
  state.SetLabel(fourcc_name(fourcc_of(format)) + " 640x480, " + std::to_string(bytes.size()) + " bytes");
}
BENCHMARK(BM_Decode)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);

/// What geoposed run does with a frame while nothing consumes the image (decode = false).
void BM_CheckMjpeg(benchmark::State& state) {
  std::vector<std::uint8_t> bytes;
  cv::imencode(".jpg", scene(), bytes, {cv::IMWRITE_JPEG_QUALITY, 90});
  const FrameLayout layout{PixelFormat::kMjpeg, kW, kH, 0};
  std::string error;
  for (auto _ : state) {
    const bool ok = check_frame(layout, bytes.data(), bytes.size(), error);
    if (!ok) state.SkipWithError(error.c_str());
    benchmark::DoNotOptimize(ok);
  }
  state.SetLabel("MJPG 640x480, checked only, " + std::to_string(bytes.size()) + " bytes");
}
BENCHMARK(BM_CheckMjpeg)->Unit(benchmark::kNanosecond);

void BM_StreamFrameGrey(benchmark::State& state) {
  testing::FakeV4l2 fake;
  fake.width = kW;
  fake.height = kH;
  V4l2StreamConfig c;
  c.path = fake.path;
  V4l2Stream s(fake, c);
  std::string error;
  if (!s.open(error)) {
    state.SkipWithError(error.c_str());
    return;
  }
  CameraCapture out;
  const std::function<TimestampNs()> now = [&] { return fake.clock(); };
  for (auto _ : state) {
    while (s.next(100, now, out, error) != V4l2Stream::Next::kFrame) {
    }
    benchmark::DoNotOptimize(out.image.data);
  }
}
BENCHMARK(BM_StreamFrameGrey)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace geoposed::drivers

BENCHMARK_MAIN();
