// SessionRecorder and Recording (daemon/recorder): the flush cadence on an injected
// clock, images renamed into place before their rows, the origin from the first fix, and
// the write error path (/dev/full behind a stream's data file: a full disk without root).

#include "geoposed/recorder/session_recorder.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <opencv2/core.hpp>
#include <thread>

#include "geoposed/core/error.hpp"
#include "geoposed/core/session_reader.hpp"
#include "geoposed/images/session_images.hpp"
#include "geoposed/recorder/recording.hpp"
#include "temp_dir.hpp"

namespace geoposed::recorder {
namespace {

namespace fs = std::filesystem;
using geoposed::testing::TempDir;
constexpr TimestampNs kMs = 1'000'000;

SessionRecorderConfig config(bool origin = true) {
  SessionRecorderConfig c;
  if (origin) c.metadata.origin = Geodetic{47.0707, 15.4395, 353.8};
  c.metadata.calibration.imu0 = ImuNoiseModel{200, 1.7e-4, 2e-5, 2e-3, 3e-4, {}, {}};
  c.metadata.calibration.gnss0 = GnssCalibration{};
  c.metadata.calibration.mag0 = MagCalibration{};
  CameraCalibration cam;
  cam.fu = cam.fv = 100, cam.pu = 16, cam.pv = 12, cam.width = 32, cam.height = 24;
  cam.rate_hz = 20;
  c.metadata.calibration.cam0 = cam;
  c.flush_period_ns = 500 * kMs;
  return c;
}

ImuSample imu(TimestampNs t) { return ImuSample{t, {0.01, 0.02, 0.03}, {0.1, 0.2, 9.81}}; }

/// Lines of `file` on disk that are complete rows (end with '\n', not a comment).
std::size_t rows_on_disk(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::size_t n = 0, start = 0;
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (all[i] != '\n') continue;
    if (all[start] != '#') ++n;
    start = i + 1;
  }
  return n;
}

std::string with_checksum(const std::string& body) {
  unsigned sum = 0;
  for (char c : body) sum ^= static_cast<unsigned char>(c);
  char hex[4];
  std::snprintf(hex, sizeof hex, "%02X", sum);
  return "$" + body + "*" + hex;
}

// Rows reach the disk at the first call at or after flush_period since the last flush,
// never later: after any call at `now`, every row recorded at or before now - period is
// on disk (what a SIGKILL at `now` keeps). The cadence follows the injected clock only.
TEST(SessionRecorder, FlushesEveryPeriodOfTheInjectedClock) {
  TempDir dir;
  SessionRecorder r(dir.path(), config());
  const fs::path csv = dir.path() / "imu0/data.csv";
  std::vector<TimestampNs> recorded_at;
  for (TimestampNs now = 0; now <= 5000 * kMs; now += 5 * kMs) {  // 200 Hz for 5 s
    r.record(imu(1'000'000'000 + now), now);
    recorded_at.push_back(now);
    std::size_t due = 0;  // rows that must be on disk by now
    for (TimestampNs t : recorded_at) due += t <= now - 500 * kMs;
    if (now % (50 * kMs) == 0) {
      ASSERT_GE(rows_on_disk(csv), due) << "at " << now / kMs << " ms";
    }
  }
  EXPECT_EQ(r.counts().flushes, 10u);  // at 0.5, 1.0, ..., 5.0 s
  EXPECT_EQ(r.counts().rows_of(StreamId::kImu0), recorded_at.size());
  // tick() flushes on time when nothing arrives, and not before.
  r.record(imu(1'000'000'000 + 5100 * kMs), 5100 * kMs);
  r.tick(5499 * kMs);
  EXPECT_EQ(r.counts().flushes, 10u);
  r.tick(5500 * kMs);
  EXPECT_EQ(r.counts().flushes, 11u);
  EXPECT_EQ(rows_on_disk(csv), recorded_at.size() + 1);
  r.close();
  const SessionLayout layout = open_session(dir.path());
  SessionReader reader(layout);
  while (reader.next()) {
  }
  EXPECT_EQ(reader.stats(StreamId::kImu0).samples, recorded_at.size() + 1);
  EXPECT_EQ(reader.stats(StreamId::kImu0).skipped, 0u);
}

// Every row of cam0/data.csv names an image that is complete on disk whenever the rows
// are looked at; no temporary file is left; an image that cannot be written gets no row.
TEST(SessionRecorder, ImagesAreInPlaceBeforeTheirRows) {
  TempDir dir;
  SessionRecorder r(dir.path(), config());
  cv::Mat img(24, 32, CV_8UC1);
  cv::RNG rng(7);
  for (int i = 0; i < 10; ++i) {
    rng.fill(img, cv::RNG::UNIFORM, 0, 256);
    const TimestampNs now = i * 300 * kMs;
    r.record(CameraFrame{2'000'000'000 + now, static_cast<std::uint64_t>(i), {}}, img.clone(), now);
    std::ifstream in(dir.path() / "cam0/data.csv");
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      const fs::path png = dir.path() / "cam0/data" / line.substr(line.find(',') + 1);
      ASSERT_TRUE(fs::is_regular_file(png)) << line;
      EXPECT_FALSE(load_image(CameraFrame{0, 0, png}).empty());
    }
  }
  for (const auto& e : fs::directory_iterator(dir.path() / "cam0/data"))
    EXPECT_NE(e.path().extension(), ".tmp") << e.path();
  EXPECT_EQ(r.counts().images, 10u);
  // The next image cannot be created (its temporary name is taken by a directory).
  const TimestampNs t = 9'000'000'000;
  fs::create_directories(dir.path() / "cam0/data" / (std::to_string(t) + ".png.tmp"));
  try {
    r.record(CameraFrame{t, 10, {}}, img, 3000 * kMs);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(std::to_string(t) + ".png.tmp"), std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(r.failed());
  r.close();  // failed: the files are still closed (what they hold flushed)
  const SessionLayout layout = open_session(dir.path());
  SessionReader reader(layout);
  std::size_t frames = 0;
  while (auto s = reader.next()) {
    const auto* f = std::get_if<CameraFrame>(&*s);
    if (!f) continue;
    ++frames;
    EXPECT_NE(f->t_ns, t);
    EXPECT_TRUE(fs::is_regular_file(f->image_path));
  }
  EXPECT_EQ(frames, 10u);
}

// No origin in the configuration: session.yaml is readable (without one) from the start,
// and replaced atomically with the first 3D fix's position once the NMEA gives one.
TEST(SessionRecorder, OriginFromTheFirstThreeDimensionalFix) {
  TempDir dir;
  SessionRecorder r(dir.path(), config(false));
  EXPECT_EQ(r.origin_source(), RecordedOrigin::kNone);
  EXPECT_FALSE(open_session(dir.path()).metadata.origin.has_value());
  TimestampNs rx = 1'000'000'000;
  // A fix without position first (quality 0), then a 3D one.
  r.record(NmeaSentence{rx, with_checksum("GPGGA,092725.00,,,,,0,00,99.99,,,,,,")}, 0);
  r.record(imu(rx + 200 * kMs), 0);
  EXPECT_FALSE(r.origin().has_value());
  rx += kMs * 1000;
  for (const std::string& body :
       {std::string("GPRMC,092726.00,A,4717.11437,N,00833.91522,E,0.004,77.52,091202,,,A"),
        std::string("GPGGA,092726.00,4717.11399,N,00833.91590,E,1,08,1.01,499.6,M,48.0,M,,"),
        std::string("GPGSA,A,3,23,29,07,08,09,18,26,28,,,,,1.94,1.18,1.54")})
    r.record(NmeaSentence{rx += kMs, with_checksum(body)}, 10 * kMs);
  EXPECT_FALSE(r.origin().has_value());  // the epoch is not complete yet
  r.record(imu(rx + 200 * kMs), 20 * kMs);
  ASSERT_TRUE(r.origin().has_value());
  EXPECT_EQ(r.origin_source(), RecordedOrigin::kFirstFix);
  EXPECT_NEAR(r.origin()->latitude_deg, 47 + 17.11399 / 60, 1e-9);
  EXPECT_NEAR(r.origin()->longitude_deg, 8 + 33.91590 / 60, 1e-9);
  EXPECT_NEAR(r.origin()->height_m, 499.6 + 48.0, 1e-6);
  const SessionLayout layout = open_session(dir.path());
  ASSERT_TRUE(layout.metadata.origin.has_value());
  EXPECT_NEAR(layout.metadata.origin->latitude_deg, r.origin()->latitude_deg, 1e-12);
  EXPECT_FALSE(fs::exists(dir.path() / "session.yaml.tmp"));
  EXPECT_TRUE(layout.metadata.calibration.imu0.has_value());  // the calibration kept
}

// A full disk: imu0/data.csv is /dev/full. The flush that fails names the file and the
// reason; the recorder is failed and writes nothing more.
TEST(SessionRecorder, WriteErrorNamesTheFileAndStops) {
  TempDir dir;
  fs::create_directories(dir.path() / "imu0");
  fs::create_symlink("/dev/full", dir.path() / "imu0/data.csv");
  SessionRecorder r(dir.path(), config());
  std::string error;
  for (TimestampNs now = 0; now <= 1000 * kMs && error.empty(); now += 5 * kMs) {
    try {
      r.record(imu(now), now);
    } catch (const InputError& e) {
      error = e.what();
    }
  }
  EXPECT_NE(error.find("imu0/data.csv"), std::string::npos) << error;
  EXPECT_NE(error.find("No space left on device"), std::string::npos) << error;
  EXPECT_TRUE(r.failed());
  EXPECT_EQ(r.error(), error);
  const auto rows = r.counts().rows_of(StreamId::kImu0);
  EXPECT_NO_THROW(r.record(imu(2'000'000'000), 2000 * kMs));
  EXPECT_NO_THROW(r.close());
  EXPECT_EQ(r.counts().rows_of(StreamId::kImu0), rows);
}

// The same through Recording's writer thread: failed() turns true, stop() says so, the
// stats carry the error, and samples offered after it are refused without counting drops.
TEST(Recording, WriteErrorStopsTheRecording) {
  TempDir dir;
  fs::create_directories(dir.path() / "imu0");
  fs::create_symlink("/dev/full", dir.path() / "imu0/data.csv");
  std::atomic<TimestampNs> clock{0};
  RecordingOptions o;
  o.clock = [&] { return clock.load(); };
  Recording rec(std::make_unique<SessionRecorder>(dir.path(), config()), o);
  rec.start();
  for (int i = 0; i < 50; ++i) ASSERT_TRUE(rec.offer(imu(i * 5 * kMs)));  // < one stream buffer
  for (int i = 0; i < 500 && rec.stats().counts.rows_of(StreamId::kImu0) < 50; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));  // bounded: written at now 0
  ASSERT_EQ(rec.stats().counts.rows_of(StreamId::kImu0), 50u);
  EXPECT_FALSE(rec.failed());     // buffered, not yet flushed
  clock = 600 * kMs;              // the next wake-up flushes: the error
  for (int i = 0; i < 500 && !rec.failed(); ++i)  // bounded wait for the writer thread
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_TRUE(rec.failed());
  EXPECT_FALSE(rec.offer(imu(10'000'000'000)));
  EXPECT_FALSE(rec.stop());
  const RecordingStats st = rec.stats();
  EXPECT_NE(st.error.find("imu0/data.csv"), std::string::npos) << st.error;
  EXPECT_EQ(st.dropped[static_cast<int>(StreamId::kImu0)], 0u);
  EXPECT_EQ(st.offered[static_cast<int>(StreamId::kImu0)], 50u);
}

// A clean stop writes every queued sample and closes: all of them are in the session.
TEST(Recording, StopWritesWhatIsQueued) {
  TempDir dir;
  RecordingOptions o;
  o.clock = [] { return TimestampNs{0}; };  // never due: only the close flushes
  Recording rec(std::make_unique<SessionRecorder>(dir.path(), config()), o);
  rec.start();
  for (int i = 0; i < 1000; ++i) {
    ASSERT_TRUE(rec.offer(imu(1'000'000'000 + i * 5 * kMs)));
    if (i % 10 == 0) {
      ASSERT_TRUE(rec.offer(MagSample{1'000'000'000 + i * 5 * kMs, {20, 0, -40}}));
    }
  }
  ASSERT_TRUE(rec.stop());
  const RecordingStats st = rec.stats();
  EXPECT_EQ(st.counts.rows_of(StreamId::kImu0), 1000u);
  EXPECT_EQ(st.counts.rows_of(StreamId::kMag0), 100u);
  SessionReader reader(open_session(dir.path()));
  while (reader.next()) {
  }
  EXPECT_EQ(reader.stats(StreamId::kImu0).samples, 1000u);
  EXPECT_EQ(reader.stats(StreamId::kMag0).samples, 100u);
}

}  // namespace
}  // namespace geoposed::recorder
