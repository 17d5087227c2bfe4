#include "geoposed/core/session_reader.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include "euroc_fixture.hpp"
#include "geoposed/core/error.hpp"
#include "temp_dir.hpp"

namespace geoposed {
namespace {

using testing::EurocFixture;
using testing::TempDir;
using testing::write_file;

TEST(SessionReader, ReadsPlainEurocFolderWithExactCounts) {
  TempDir dir;
  testing::write_euroc_fixture(dir.path());
  const SessionLayout layout = open_session(dir.path());
  EXPECT_TRUE(layout.plain_euroc);
  EXPECT_FALSE(layout.metadata.origin);
  ASSERT_TRUE(layout.has(StreamId::kImu0));
  ASSERT_TRUE(layout.has(StreamId::kCam0));
  ASSERT_TRUE(layout.has(StreamId::kGroundTruth));
  EXPECT_FALSE(layout.has(StreamId::kGnss0));

  SessionReader reader(layout);
  TimestampNs last = 0;
  int imu = 0, cam = 0, truth = 0;
  while (auto s = reader.next()) {
    EXPECT_GE(timestamp_of(*s), last);
    last = timestamp_of(*s);
    imu += std::holds_alternative<ImuSample>(*s);
    cam += std::holds_alternative<CameraFrame>(*s);
    truth += std::holds_alternative<GroundTruthState>(*s);
  }
  EXPECT_EQ(imu, EurocFixture::kImuRowsGood);
  EXPECT_EQ(cam, EurocFixture::kCamRows);
  EXPECT_EQ(truth, EurocFixture::kTruthRows);
  const StreamStats& st = reader.stats(StreamId::kImu0);
  EXPECT_EQ(st.samples, 8u);
  EXPECT_EQ(st.skipped, 2u);
  EXPECT_EQ(st.skipped_by_reason.at("not a number"), 1u);
  EXPECT_EQ(st.skipped_by_reason.at("timestamp decreases"), 1u);
  EXPECT_NEAR(st.mean_rate_hz(), 7.0 / 0.040, 1e-6);  // 8 samples over 40 ms

  ASSERT_EQ(reader.skipped_rows().size(), 2u);
  EXPECT_EQ(reader.skipped_rows()[0].line, 6u);
  EXPECT_EQ(reader.skipped_rows()[0].file, layout.data_file(StreamId::kImu0));
  EXPECT_NE(reader.skipped_rows()[0].detail.find("field 4"), std::string::npos);
  EXPECT_EQ(reader.skipped_rows()[1].line, 9u);
}

TEST(SessionReader, EurocCalibrationFromSensorYaml) {
  TempDir dir;
  testing::write_euroc_fixture(dir.path());
  const SessionLayout layout = open_session(dir.path());
  const auto& cam = *layout.metadata.calibration.cam0;
  EXPECT_DOUBLE_EQ(cam.fu, 458.654);
  EXPECT_EQ(cam.width, 752);
  EXPECT_EQ(cam.distortion_model, DistortionModel::kRadTan);
  ASSERT_EQ(cam.distortion_coeffs.size(), 4u);
  EXPECT_DOUBLE_EQ(cam.distortion_coeffs[3], 1.76187114e-05);
  // T_cam_imu = inverse(T_BS[cam0]) * T_BS[imu0], with T_BS[imu0] = I here:
  // the camera origin in B is T_BS[cam0]'s translation.
  const Eigen::Vector3d p_B_cam = cam.T_cam_imu.inverse().translation();
  EXPECT_NEAR(p_B_cam.x(), -0.0216401454975, 1e-9);
  EXPECT_NEAR(p_B_cam.y(), -0.064676986768, 1e-9);
  EXPECT_NEAR(p_B_cam.z(), 0.00981073058949, 1e-9);
  const auto& imu = *layout.metadata.calibration.imu0;
  EXPECT_DOUBLE_EQ(imu.gyroscope_noise_density, 1.6968e-04);
  EXPECT_DOUBLE_EQ(imu.update_rate_hz, 200);
}

TEST(SessionReader, GroundTruthColumnsAndBiases) {
  TempDir dir;
  testing::write_euroc_fixture(dir.path());
  const auto truth = read_ground_truth(open_session(dir.path()));
  ASSERT_EQ(truth.size(), 4u);
  EXPECT_NEAR(truth[0].p_WB.x(), 4.688319, 1e-12);
  ASSERT_TRUE(truth[0].v_WB && truth[0].b_g && truth[0].b_a);
  EXPECT_NEAR(truth[0].b_a->z(), 0.075593, 1e-12);
  EXPECT_NEAR(truth[0].q_WB.norm(), 1.0, 1e-12);
}

std::string minimal_yaml(const std::string& extra) {
  return "format: geoposed-session\nversion: 1\n" + extra;
}

const char* kImuBlock =
    "imu0:\n  update_rate: 200.0\n  gyroscope_noise_density: 1.7e-4\n"
    "  gyroscope_random_walk: 2.0e-5\n  accelerometer_noise_density: 2.0e-3\n"
    "  accelerometer_random_walk: 3.0e-4\n";

// A recorder killed mid-row leaves a last line without its newline, which may still parse
// (a number cut short): it is skipped as "truncated row", named with its line, and the
// rows before it are read.
TEST(SessionReader, TruncatedLastRowIsSkippedAndNamed) {
  TempDir dir;
  write_file(dir / "session.yaml", minimal_yaml(kImuBlock));
  write_file(dir / "imu0/data.csv",
             "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
             "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n"
             "1000,0,0,0,0,0,9.81\n2000,0,0,0,0,0,9.81\n3000,0,0,0,0,0,9.8");
  write_file(dir / "gnss0/nmea.txt", "1000 $GPGGA,1*00\n2000 $GPGG");
  write_file(dir / "session.yaml",
             minimal_yaml(std::string(kImuBlock) + "gnss0:\n  p_imu_antenna: [0, 0, 0]\n"));
  SessionReader reader(open_session(dir.path()));
  while (reader.next()) {
  }
  EXPECT_EQ(reader.stats(StreamId::kImu0).samples, 2u);
  EXPECT_EQ(reader.stats(StreamId::kImu0).skipped_by_reason.at("truncated row"), 1u);
  EXPECT_EQ(reader.stats(StreamId::kGnss0).samples, 1u);
  EXPECT_EQ(reader.stats(StreamId::kGnss0).skipped_by_reason.at("truncated row"), 1u);
  bool named = false;
  for (const SkippedRow& r : reader.skipped_rows())
    named |= r.file == dir / "imu0/data.csv" && r.line == 4 && r.reason == "truncated row";
  EXPECT_TRUE(named);
}

TEST(SessionReader, MissingCalibrationKeyIsAnErrorThatNamesIt) {
  TempDir dir;
  write_file(dir / "imu0/data.csv", "#timestamp [ns],a,b,c,d,e,f\n1,0,0,0,0,0,9.81\n");
  write_file(
      dir / "session.yaml",
      minimal_yaml("imu0:\n  update_rate: 200.0\n  gyroscope_noise_density: 1.7e-4\n"
                   "  gyroscope_random_walk: 2.0e-5\n  accelerometer_random_walk: 3.0e-4\n"));
  try {
    open_session(dir.path());
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("imu0.accelerometer_noise_density"), std::string::npos)
        << e.what();
    EXPECT_EQ(e.file(), dir / "session.yaml");
    EXPECT_EQ(e.line(), 4u);  // the imu0 mapping starts on line 4
  }
}

TEST(SessionReader, MissingBlockForPresentStreamIsAnError) {
  TempDir dir;
  write_file(dir / "gnss0/nmea.txt", "1 $GPGGA\n");
  write_file(dir / "session.yaml", minimal_yaml(""));
  EXPECT_THROW(
      {
        try {
          open_session(dir.path());
        } catch (const InputError& e) {
          EXPECT_NE(std::string(e.what()).find("gnss0: missing"), std::string::npos);
          throw;
        }
      },
      InputError);
}

TEST(SessionReader, GroundTruthNeedsOrigin) {
  TempDir dir;
  write_file(dir / "state_groundtruth_estimate0/data.csv", "#t\n1,0,0,0,1,0,0,0\n");
  write_file(dir / "session.yaml", minimal_yaml(""));
  EXPECT_THROW(open_session(dir.path()), InputError);
}

TEST(SessionReader, RejectsWrongFormatAndVersion) {
  TempDir dir;
  write_file(dir / "session.yaml", "format: something-else\nversion: 1\n");
  EXPECT_THROW(open_session(dir.path()), InputError);
  write_file(dir / "session.yaml", "format: geoposed-session\nversion: 2\n");
  EXPECT_THROW(open_session(dir.path()), InputError);
  write_file(dir / "session.yaml", "format: geoposed-session\nversion: [1\n");
  EXPECT_THROW(open_session(dir.path()), InputError);
  EXPECT_THROW(open_session(dir / "does-not-exist"), InputError);
}

TEST(SessionReader, StreamsUnderMav0AndMergedOrderWithTies) {
  TempDir dir;
  write_file(dir / "session.yaml", minimal_yaml(std::string(kImuBlock) +
                                                "mag0: {}\ngnss0:\n  p_imu_antenna: [0, 0, 0.05]\n"
                                                "unknown_key: 3\n"));
  write_file(dir / "mav0/imu0/data.csv", "#h\n100,0,0,0,0,0,9.81\n200,0,0,0,0,0,9.81\n");
  write_file(dir / "mag0/data.csv", "#h\n100,20,0,-40\n150,20,0,-40\n");
  write_file(dir / "gnss0/nmea.txt",
             "120 $GNGGA,123519.00,4704.2420,N,01526.3700,E,1,12,0.9,353.8,M,47.6,M,,*5B\n"
             "garbage-without-timestamp\n"
             "130 \n"
             "140 \x01\x02 binary noise is kept for the NMEA parser to judge\n");
  write_file(dir / "pps0/data.csv", "#timestamp [ns]\n100\n");
  const SessionLayout layout = open_session(dir.path());
  EXPECT_EQ(layout.stream_dir(StreamId::kImu0), dir / "mav0" / "imu0");
  ASSERT_EQ(layout.notes.size(), 1u);
  EXPECT_NE(layout.notes[0].find("unknown_key"), std::string::npos);

  SessionReader reader(layout);
  std::vector<std::size_t> kinds;
  std::vector<TimestampNs> times;
  while (auto s = reader.next()) {
    kinds.push_back(s->index());
    times.push_back(timestamp_of(*s));
  }
  // Ties at t = 100 in kAllStreams order: imu0, mag0, pps0.
  const std::vector<TimestampNs> expected_times{100, 100, 100, 120, 140, 150, 200};
  EXPECT_EQ(times, expected_times);
  EXPECT_EQ(kinds[0], 0u);  // ImuSample
  EXPECT_EQ(kinds[1], 1u);  // MagSample
  EXPECT_EQ(kinds[2], 4u);  // PpsEdge
  const StreamStats& gnss = reader.stats(StreamId::kGnss0);
  EXPECT_EQ(gnss.samples, 2u);
  EXPECT_EQ(gnss.skipped, 2u);
  EXPECT_EQ(gnss.skipped_by_reason.at("bad timestamp"), 1u);
  EXPECT_EQ(gnss.skipped_by_reason.at("no sentence"), 1u);
}

TEST(SessionReader, MemoryDoesNotHoldTheSession) {
  // Rows are read on demand: after opening, nothing but one head row per stream is held.
  // We check behaviour, not bytes: appending to a stream after the reader has passed
  // the earlier rows is seen, which only a streaming reader does.
  TempDir dir;
  write_file(dir / "session.yaml", minimal_yaml(kImuBlock));
  write_file(dir / "imu0/data.csv", "#h\n1,0,0,0,0,0,9.81\n2,0,0,0,0,0,9.81\n");
  SessionReader reader(open_session(dir.path()));
  ASSERT_TRUE(reader.next());
  {
    std::ofstream append(dir / "imu0/data.csv", std::ios::app);
    append << "3,0,0,0,0,0,9.81\n";
  }
  ASSERT_TRUE(reader.next());
  ASSERT_TRUE(reader.next());
  EXPECT_FALSE(reader.next());
}

// ------------------------------------------------------------ timestamp outliers

constexpr TimestampNs kT0 = 1'403'636'579'758'555'392;  // a real host clock (~1.4e18)
constexpr TimestampNs kDt = 5'000'000;                  // 200 Hz

/// An imu0/data.csv of `rows` rows at 200 Hz from kT0, with row `k` (0-based) replaced by
/// one at time `t_k`.
std::string imu_csv(int rows, int k, TimestampNs t_k) {
  std::string csv = "#timestamp [ns],w_x,w_y,w_z,a_x,a_y,a_z\n";
  for (int i = 0; i < rows; ++i)
    csv += std::to_string(i == k ? t_k : kT0 + i * kDt) + ",0,0,0,0,0,9.81\n";
  return csv;
}

struct ReadStream {
  std::vector<TimestampNs> times;
  StreamStats stats;
  std::vector<SkippedRow> skipped;
};

/// Reads a session of one stream, `id`.
ReadStream read_stream(const std::filesystem::path& dir, StreamId id) {
  SessionReader reader(open_session(dir));
  ReadStream r;
  while (auto s = reader.next()) r.times.push_back(timestamp_of(*s));
  r.stats = reader.stats(id);
  r.skipped = reader.skipped_rows();
  return r;
}

TEST(SessionReader, ATimestampOutlierSkipsExactlyThatRow) {
  // One row far in the future (9e18, and a realistic +1e15 ns glitch) among 21,000: only
  // that row is skipped, as an outlier; every later row is read.
  for (const TimestampNs spike :
       {TimestampNs{9'000'000'000'000'000'000}, kT0 + 5000 * kDt + 1'000'000'000'000'000}) {
    TempDir dir;
    write_file(dir / "session.yaml", minimal_yaml(kImuBlock));
    write_file(dir / "imu0/data.csv", imu_csv(21'000, 5000, spike));
    const ReadStream r = read_stream(dir.path(), StreamId::kImu0);
    EXPECT_EQ(r.stats.samples, 20'999u) << spike;
    EXPECT_EQ(r.stats.skipped, 1u) << spike;
    EXPECT_EQ(r.stats.skipped_by_reason.count("timestamp decreases"), 0u) << spike;
    EXPECT_EQ(r.stats.skipped_by_reason.at("timestamp outlier"), 1u) << spike;
    ASSERT_EQ(r.skipped.size(), 1u);
    EXPECT_EQ(r.skipped[0].line, 5002u);  // header + 0-based row 5000
    EXPECT_EQ(r.stats.last_ns, kT0 + 20'999 * kDt);
    EXPECT_TRUE(std::is_sorted(r.times.begin(), r.times.end()));
  }
}

TEST(SessionReader, AFirstRowOutlierIsSkippedAndABackwardRowAfterItIsNot) {
  {  // the first row far ahead of all the others: it is the outlier
    TempDir dir;
    write_file(dir / "session.yaml", minimal_yaml(kImuBlock));
    write_file(dir / "imu0/data.csv", imu_csv(100, 0, 9'000'000'000'000'000'000));
    const ReadStream r = read_stream(dir.path(), StreamId::kImu0);
    EXPECT_EQ(r.stats.samples, 99u);
    EXPECT_EQ(r.stats.skipped_by_reason.at("timestamp outlier"), 1u);
    ASSERT_EQ(r.skipped.size(), 1u);
    EXPECT_EQ(r.skipped[0].line, 2u);
    EXPECT_EQ(r.stats.first_ns, kT0 + kDt);
  }
  {  // the second row far back (a stray "100"): the first row is right, the second not
    TempDir dir;
    write_file(dir / "session.yaml", minimal_yaml(kImuBlock));
    write_file(dir / "imu0/data.csv", imu_csv(100, 1, 100));
    const ReadStream r = read_stream(dir.path(), StreamId::kImu0);
    EXPECT_EQ(r.stats.samples, 99u);
    EXPECT_EQ(r.stats.skipped_by_reason.at("timestamp decreases"), 1u);
    ASSERT_EQ(r.skipped.size(), 1u);
    EXPECT_EQ(r.skipped[0].line, 3u);
    EXPECT_EQ(r.stats.first_ns, kT0);
  }
}

TEST(SessionReader, AClockThatStepsBackSkipsTheRowsBehindAsDecreasing) {
  // Rows after a step back stay skipped until the stream is past the last good row.
  TempDir dir;
  write_file(dir / "session.yaml", minimal_yaml(kImuBlock));
  write_file(dir / "imu0/data.csv",
             "#t\n100,0,0,0,0,0,9.8\n200,0,0,0,0,0,9.8\n300,0,0,0,0,0,9.8\n"
             "10,0,0,0,0,0,9.8\n20,0,0,0,0,0,9.8\n30,0,0,0,0,0,9.8\n400,0,0,0,0,0,9.8\n");
  const ReadStream r = read_stream(dir.path(), StreamId::kImu0);
  EXPECT_EQ(r.times, (std::vector<TimestampNs>{100, 200, 300, 400}));
  EXPECT_EQ(r.stats.skipped_by_reason.at("timestamp decreases"), 3u);
  EXPECT_EQ(r.stats.skipped_by_reason.count("timestamp outlier"), 0u);
}

TEST(SessionReader, NmeaLinesWithGarbageDigitPrefixes) {
  // Serial noise that happens to start with digits: each such line costs itself only.
  const std::string gga = "$GNGGA,123519.00,4704.2420,N,01526.3700,E,1,12,0.9,353.8,M,47.6,M,,*5B";
  std::string nmea;
  for (int i = 0; i < 50; ++i) {
    nmea += std::to_string(kT0 + i * TimestampNs{100'000'000}) + " " + gga + "\n";
    if (i == 10) nmea += "12345 \x13\x37garbage\n";             // far back
    if (i == 20) nmea += "9000000000000000000 $GNG*garbage\n";  // far ahead
    if (i == 30) nmea += "99999999999999999999999 $GNGGA,1\n";  // no int64
    if (i == 40) nmea += "1403636580001000000$GNGGA,12\n";      // no space
    if (i == 45)                                                // +1e15 ns ahead
      nmea +=
          std::to_string(kT0 + 45 * TimestampNs{100'000'000} + 1'000'000'000'000'000) + " $GN,x\n";
  }
  TempDir dir;
  write_file(dir / "session.yaml", minimal_yaml("gnss0:\n  p_imu_antenna: [0, 0, 0.05]\n"));
  write_file(dir / "gnss0/nmea.txt", nmea);
  const ReadStream r = read_stream(dir.path(), StreamId::kGnss0);
  EXPECT_EQ(r.stats.samples, 50u);
  EXPECT_EQ(r.stats.skipped, 5u);
  EXPECT_EQ(r.stats.skipped_by_reason.at("timestamp decreases"), 1u);
  EXPECT_EQ(r.stats.skipped_by_reason.at("timestamp outlier"), 2u);
  EXPECT_EQ(r.stats.skipped_by_reason.at("bad timestamp"), 2u);
  EXPECT_EQ(r.stats.last_ns, kT0 + 49 * TimestampNs{100'000'000});
  EXPECT_TRUE(std::is_sorted(r.times.begin(), r.times.end()));
}

// Found by tests/fuzz (session_yaml): a scalar where a mapping belongs threw yaml-cpp's
// BadSubscript, and a key that is a mapping its BadConversion, out of open_session.
TEST(SessionReader, YamlOfTheWrongShapeIsAnErrorNamingFileAndLine) {
  const std::pair<const char*, const char*> cases[] = {
      {"origin: 47.07\n", "origin: expected a mapping"},
      {"gnss0: [0, 0, 0.05]\n", "gnss0: expected a mapping"},
      {"{a: 1}: 2\n", "a key must be a name"},
  };
  for (const auto& [extra, text] : cases) {
    TempDir dir;
    write_file(dir / "gnss0/nmea.txt", "1 $GPGGA\n");
    write_file(dir / "session.yaml", minimal_yaml(extra));
    try {
      open_session(dir.path());
      ADD_FAILURE() << extra << " accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), dir / "session.yaml");
      EXPECT_EQ(e.line(), 3u) << e.what();
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
    }
  }
}

// Found by tests/fuzz (session_yaml): `resolution: [752, 4.8e123]` was cast to int
// (undefined behaviour, UBSan's report); now an error naming the key.
TEST(SessionReader, AResolutionOutOfRangeIsAnError) {
  for (const char* res : {"[752, 4.8e123]", "[752.5, 480]", "[0, 480]", "[65536, 480]"}) {
    TempDir dir;
    write_file(dir / "cam0/data.csv", "#t,f\n1,1.png\n");
    write_file(dir / "session.yaml",
               minimal_yaml(std::string("cam0:\n  camera_model: pinhole\n"
                                        "  intrinsics: [400, 400, 320, 240]\n"
                                        "  distortion_model: none\n  resolution: ") +
                            res + "\n  T_cam_imu: [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]\n"));
    try {
      open_session(dir.path());
      ADD_FAILURE() << res << " accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), dir / "session.yaml");
      EXPECT_NE(std::string(e.what()).find("cam0.resolution"), std::string::npos) << e.what();
    }
  }
}

// imu0's declared bias spread (core/calibration.hpp): optional, read when given, and a
// sigma out of its range is an error naming the file and the key.
TEST(SessionReader, TheImuBiasSpreadIsReadWhenDeclaredAndCheckedForRange) {
  const std::string imu =
      "imu0:\n  update_rate: 200\n  gyroscope_noise_density: 1.7e-4\n"
      "  gyroscope_random_walk: 2e-5\n  accelerometer_noise_density: 2e-3\n"
      "  accelerometer_random_walk: 3e-4\n";
  {
    TempDir dir;
    write_file(dir / "imu0/data.csv", "#t,wx,wy,wz,ax,ay,az\n");
    write_file(dir / "session.yaml", minimal_yaml(imu));
    const SessionLayout layout = open_session(dir.path());
    EXPECT_FALSE(layout.metadata.calibration.imu0->gyroscope_bias_sigma);  // raw or unknown
    EXPECT_FALSE(layout.metadata.calibration.imu0->accelerometer_bias_sigma);
    EXPECT_TRUE(layout.notes.empty()) << layout.notes.front();
  }
  {
    TempDir dir;
    write_file(dir / "imu0/data.csv", "#t,wx,wy,wz,ax,ay,az\n");
    write_file(dir / "session.yaml", minimal_yaml(imu + "  gyroscope_bias_sigma: 0.002\n"
                                                        "  accelerometer_bias_sigma: 0.04\n"));
    const SessionLayout layout = open_session(dir.path());
    EXPECT_EQ(layout.metadata.calibration.imu0->gyroscope_bias_sigma, 0.002);
    EXPECT_EQ(layout.metadata.calibration.imu0->accelerometer_bias_sigma, 0.04);
    EXPECT_TRUE(layout.notes.empty()) << layout.notes.front();  // known keys
  }
  for (const char* bad : {"  gyroscope_bias_sigma: 0\n", "  gyroscope_bias_sigma: 2\n",
                          "  accelerometer_bias_sigma: -0.1\n", "  accelerometer_bias_sigma: .nan\n"}) {
    TempDir dir;
    write_file(dir / "imu0/data.csv", "#t,wx,wy,wz,ax,ay,az\n");
    write_file(dir / "session.yaml", minimal_yaml(imu + bad));
    try {
      open_session(dir.path());
      ADD_FAILURE() << bad << " accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), dir / "session.yaml");
      const std::string key = std::string(bad).substr(2, std::string(bad).find(':') - 2);
      EXPECT_NE(std::string(e.what()).find("imu0." + key), std::string::npos) << e.what();
    }
  }
}

TEST(SessionReader, NonFiniteYamlNumbersAreErrorsNamingFileLineAndKey) {
  for (const char* bad : {".nan", ".inf", "-.inf", ".NaN"}) {
    TempDir dir;
    write_file(dir / "session.yaml", minimal_yaml(std::string("origin:\n  latitude_deg: ") + bad +
                                                  "\n  longitude_deg: 15.4\n  height_m: 353.8\n"));
    try {
      open_session(dir.path());
      ADD_FAILURE() << bad << " accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), dir / "session.yaml");
      EXPECT_EQ(e.line(), 4u) << e.what();
      EXPECT_NE(std::string(e.what()).find("origin.latitude_deg"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("finite"), std::string::npos) << e.what();
    }
  }
  // In a list (T_cam_imu, intrinsics, ...), and in an IMU density, through the same helper.
  TempDir dir;
  write_file(dir / "imu0/data.csv", "#t\n1,0,0,0,0,0,9.81\n");
  write_file(dir / "session.yaml",
             minimal_yaml("gnss0:\n  p_imu_antenna: [0, .nan, 0.05]\n" + std::string(kImuBlock)));
  EXPECT_THROW(open_session(dir.path()), InputError);
  write_file(dir / "session.yaml",
             minimal_yaml("imu0:\n  update_rate: 200.0\n  gyroscope_noise_density: .inf\n"
                          "  gyroscope_random_walk: 2.0e-5\n  accelerometer_noise_density: 2e-3\n"
                          "  accelerometer_random_walk: 3.0e-4\n"));
  try {
    open_session(dir.path());
    ADD_FAILURE() << "gyroscope_noise_density: .inf accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 5u) << e.what();
    EXPECT_NE(std::string(e.what()).find("imu0.gyroscope_noise_density"), std::string::npos);
  }
}

TEST(SessionReader, NonFiniteEurocSensorYamlNumberIsAnError) {
  TempDir dir;
  testing::write_euroc_fixture(dir.path());
  const auto yaml = dir / "mav0" / "imu0" / "sensor.yaml";
  std::string text = testing::read_file(yaml);
  const std::string key = "gyroscope_noise_density: ";
  const auto at = text.find(key);
  ASSERT_NE(at, std::string::npos);
  text.replace(at + key.size(), text.find('\n', at) - at - key.size(), ".nan");
  write_file(yaml, text);
  try {
    open_session(dir.path());
    ADD_FAILURE() << "a .nan in sensor.yaml accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), yaml);
    EXPECT_GT(e.line(), 0u);
    EXPECT_NE(std::string(e.what()).find("gyroscope_noise_density"), std::string::npos);
  }
}

TEST(SessionReader, AStreamFolderWithoutAReadableDataFileIsAnError) {
  {  // imu0/ without data.csv
    TempDir dir;
    write_file(dir / "session.yaml", minimal_yaml(kImuBlock));
    std::filesystem::create_directories(dir / "imu0");
    try {
      open_session(dir.path());
      ADD_FAILURE() << "imu0/ without data.csv accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), dir / "imu0" / "data.csv") << e.what();
      EXPECT_NE(std::string(e.what()).find("missing"), std::string::npos) << e.what();
    }
  }
  {  // data.csv that is not a file
    TempDir dir;
    write_file(dir / "session.yaml", minimal_yaml(kImuBlock));
    std::filesystem::create_directories(dir / "imu0" / "data.csv");
    EXPECT_THROW(open_session(dir.path()), InputError);
  }
  {  // data.csv a dangling symbolic link
    TempDir dir;
    write_file(dir / "session.yaml", minimal_yaml(kImuBlock));
    std::filesystem::create_directories(dir / "imu0");
    std::filesystem::create_symlink(dir / "gone.csv", dir / "imu0" / "data.csv");
    try {
      open_session(dir.path());
      ADD_FAILURE() << "a dangling data.csv link accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), dir / "imu0" / "data.csv") << e.what();
    }
  }
  if (::geteuid() != 0) {  // data.csv that cannot be read (root reads it anyway)
    TempDir dir;
    write_file(dir / "session.yaml", minimal_yaml(kImuBlock));
    write_file(dir / "imu0/data.csv", "#t\n1,0,0,0,0,0,9.81\n");
    std::filesystem::permissions(dir / "imu0/data.csv", std::filesystem::perms::none);
    try {
      open_session(dir.path());
      ADD_FAILURE() << "unreadable data.csv accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), dir / "imu0" / "data.csv") << e.what();
    }
    std::filesystem::permissions(dir / "imu0/data.csv", std::filesystem::perms::owner_all);
  }
  {  // under mav0/ too
    TempDir dir;
    testing::write_euroc_fixture(dir.path());
    std::filesystem::remove(dir / "mav0" / "cam0" / "data.csv");
    try {
      open_session(dir.path());
      ADD_FAILURE() << "mav0/cam0/ without data.csv accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), dir / "mav0" / "cam0" / "data.csv") << e.what();
    }
  }
}

// The row layer the fuzz harness feeds from memory is the one the file reader uses:
// the same text gives the same samples and the same skipped rows (file, line, reason)
// from an istream as from the session's file.
TEST(StreamRows, FromMemoryTheSameAsTheSessionReaderFromTheFile) {
  const std::string csv =
      "#t\n1000,0,0,0,0,0,9.81\nnot,a,row\n3000,0,0,0,0,0,9.81\n"
      "9000000000000000000,0,0,0,0,0,9.81\n4000,0,0,0,0,0,9.8\n2000,0,0,0,0,0,1\n"
      "5000,1,2,3,4,5,6\n6000,0,0";
  TempDir dir;
  write_file(dir / "session.yaml", minimal_yaml(kImuBlock));
  write_file(dir / "imu0/data.csv", csv);
  const ReadStream file = read_stream(dir.path(), StreamId::kImu0);

  std::istringstream in(csv);
  StreamRows rows(StreamId::kImu0, dir / "imu0", dir / "imu0/data.csv", in);
  std::vector<TimestampNs> times;
  std::vector<SkippedRow> skipped;
  while (auto s = rows.read([&](const SkippedRow& r) { skipped.push_back(r); }))
    times.push_back(timestamp_of(*s));
  EXPECT_EQ(times, file.times);
  EXPECT_EQ(times, (std::vector<TimestampNs>{1000, 3000, 4000, 5000}));
  ASSERT_EQ(skipped.size(), file.skipped.size());
  for (std::size_t i = 0; i < skipped.size(); ++i) {
    EXPECT_EQ(skipped[i].file, file.skipped[i].file);
    EXPECT_EQ(skipped[i].line, file.skipped[i].line);
    EXPECT_EQ(skipped[i].reason, file.skipped[i].reason);
  }
  ASSERT_EQ(skipped.size(), 4u);  // not a row, the outlier, 2000 decreasing, truncated
  EXPECT_EQ(skipped[1].reason, "timestamp outlier");
  EXPECT_EQ(skipped[1].line, 5u);
}

// read_session_yaml (what the session_yaml fuzz harness calls with text) checks what
// open_session checks with the file: the same metadata, the same errors.
TEST(SessionReader, SessionYamlFromTextIsReadAsFromTheFile) {
  TempDir dir;
  write_file(dir / "imu0/data.csv", "1000,0,0,0,0,0,9.81\n");
  const std::string good = minimal_yaml(kImuBlock);
  write_file(dir / "session.yaml", good);
  const SessionLayout opened = open_session(dir.path());
  SessionLayout layout = opened;
  layout.metadata = {};
  layout.notes.clear();
  read_session_yaml(layout, good, dir / "session.yaml");
  ASSERT_TRUE(layout.metadata.calibration.imu0);
  EXPECT_EQ(layout.metadata.calibration.imu0->gyroscope_noise_density,
            opened.metadata.calibration.imu0->gyroscope_noise_density);
  EXPECT_EQ(layout.metadata.origin.has_value(), opened.metadata.origin.has_value());
  // Without the imu0 block, the present stream is missing its calibration: both refuse.
  const std::string bad = minimal_yaml("");
  write_file(dir / "session.yaml", bad);
  std::string from_file, from_text;
  try {
    open_session(dir.path());
  } catch (const InputError& e) {
    from_file = e.what();
  }
  layout.metadata = {};
  try {
    read_session_yaml(layout, bad, dir / "session.yaml");
  } catch (const InputError& e) {
    from_text = e.what();
  }
  EXPECT_NE(from_file.find("imu0: missing"), std::string::npos) << from_file;
  EXPECT_EQ(from_text, from_file);
}

}  // namespace
}  // namespace geoposed
