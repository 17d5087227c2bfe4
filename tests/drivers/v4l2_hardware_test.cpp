// The V4L2 driver on real hardware, where there is any: every /dev/video* node that is a
// capture device with a format geoposed decodes is opened through the real system calls
// and read for up to 2 s. Skips, saying why, where there is no /dev/video* (this VM) or
// none can be opened.

#include <gtest/gtest.h>

#include <filesystem>

#include "geoposed/drivers/v4l2/camera.hpp"

namespace geoposed::drivers {
namespace {

TEST(V4l2Hardware, CapturesFromEveryCameraThatOpens) {
  std::vector<std::string> nodes;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator("/dev", ec)) {
    const std::string n = e.path().filename().string();
    if (n.rfind("video", 0) == 0) nodes.push_back(e.path().string());
  }
  if (nodes.empty()) GTEST_SKIP() << "no /dev/video* on this machine: no camera to test";
  std::sort(nodes.begin(), nodes.end());
  std::vector<std::string> why_not;
  int tested = 0;
  for (const std::string& node : nodes) {
    V4l2StreamConfig sc;
    sc.path = node;
    V4l2Stream probe(system_v4l2_syscalls(), sc);
    std::string error;
    if (!probe.open(error)) {  // metadata nodes, permissions, busy cameras
      why_not.push_back(error);
      continue;
    }
    probe.close();
    SCOPED_TRACE(node);
    V4l2CameraConfig c;
    c.stream = sc;
    std::vector<TimestampNs> times;
    V4l2Camera camera(system_v4l2_syscalls(), c, [] { return monotonic_now(); },
                      [&](const CameraFrameOut& f) { times.push_back(f.capture.t_ns); });
    const TimestampNs end = monotonic_now() + 2 * kNanosecondsPerSecond;
    while (monotonic_now() < end && times.size() < 30) camera.step();
    ASSERT_FALSE(times.empty()) << "no frame in 2 s from " << camera.info().describe();
    for (std::size_t i = 1; i < times.size(); ++i) EXPECT_GT(times[i], times[i - 1]);
    EXPECT_LT(std::abs(monotonic_now() - times.back()), 5 * kNanosecondsPerSecond)
        << "frame times are not on CLOCK_MONOTONIC";
    std::cout << node << ": " << camera.info().describe() << ", " << times.size()
              << " frames, " << camera.stats().stream.dropped << " dropped\n";
    ++tested;
  }
  if (tested == 0) {
    std::string all;
    for (const std::string& w : why_not) all += "\n  " + w;
    GTEST_SKIP() << "no /dev/video* node opened as a camera:" << all;
  }
}

}  // namespace
}  // namespace geoposed::drivers
