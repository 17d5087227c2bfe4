#include "geoposed/core/session_writer.hpp"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "geoposed/core/session_reader.hpp"
#include "geoposed/images/session_images.hpp"
#include "temp_dir.hpp"

namespace geoposed {
namespace {

using testing::TempDir;

SessionMetadata full_metadata() {
  SessionMetadata m;
  m.name = "writer test";
  m.origin = Geodetic{47.0707, 15.4395, 353.8};
  CameraCalibration cam;
  cam.fu = 500.25, cam.fv = 501.5, cam.pu = 320.1, cam.pv = 239.9;
  cam.distortion_model = DistortionModel::kRadTan;
  cam.distortion_coeffs = {-0.1, 0.01, 1e-4, -2e-4};
  cam.width = 64, cam.height = 48;
  cam.T_cam_imu.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()).toRotationMatrix();
  cam.T_cam_imu.translation() = Eigen::Vector3d(0.01, -0.02, 0.03);
  cam.timeshift_cam_imu_s = 0.0025;
  cam.rate_hz = 20;
  m.calibration.cam0 = cam;
  m.calibration.imu0 = ImuNoiseModel{200, 1.7e-4, 2e-5, 2e-3, 3e-4, 0.004, 0.06};
  m.calibration.gnss0 = GnssCalibration{Eigen::Vector3d(0, 0.1, 0.05)};
  m.calibration.mag0 = MagCalibration{4.5, 1.5};  // declared hard-iron sigma 1.5 uT
  return m;
}

void write_some(const std::filesystem::path& dir) {
  SessionWriter w(dir, full_metadata());
  for (int i = 0; i < 5; ++i) {
    const TimestampNs t = 1'000'000'000 + i * 5'000'000;
    w.write(ImuSample{t, {0.1 * i, 1.0 / 3.0, -2e-17}, {0.2, -0.3, 9.80665}});
    w.write(MagSample{t, {21.5, 0.25, -43.0}});
    GroundTruthState g{t,
                       {1.0 / 7.0, 2, 3},
                       Eigen::Quaterniond(Eigen::AngleAxisd(0.1 * i, Eigen::Vector3d::UnitZ())),
                       Eigen::Vector3d(1, 0, 0),
                       Eigen::Vector3d(1e-3, 0, 0),
                       Eigen::Vector3d(0, 0.02, 0)};
    w.write(g);
  }
  w.write(NmeaSentence{1'000'100'000, "$GPGGA,bad*00"});
  w.write(PpsEdge{1'000'000'000, 0});
  cv::Mat img(48, 64, CV_8UC1);
  cv::RNG rng(42);  // fixed seed: the same image both times
  rng.fill(img, cv::RNG::UNIFORM, 0, 256);
  write_frame(w, CameraFrame{1'010'000'000, 0, {}}, img);
}

TEST(SessionWriter, RoundTripsThroughTheReaderExactly) {
  TempDir dir;
  write_some(dir.path());
  const SessionLayout layout = open_session(dir.path());
  EXPECT_EQ(layout.streams.size(), 6u);
  EXPECT_EQ(layout.metadata.name, "writer test");
  const auto& cam = *layout.metadata.calibration.cam0;
  EXPECT_EQ(cam.fu, 500.25);
  EXPECT_EQ(cam.distortion_coeffs[3], -2e-4);
  EXPECT_TRUE(cam.T_cam_imu.isApprox(full_metadata().calibration.cam0->T_cam_imu, 1e-12));
  EXPECT_EQ(cam.timeshift_cam_imu_s, 0.0025);
  EXPECT_EQ(*layout.metadata.calibration.mag0->declination_deg, 4.5);
  ASSERT_TRUE(layout.metadata.calibration.mag0->hard_iron_sigma_uT);
  EXPECT_EQ(*layout.metadata.calibration.mag0->hard_iron_sigma_uT, 1.5);
  EXPECT_EQ(layout.metadata.calibration.gnss0->p_imu_antenna.y(), 0.1);
  EXPECT_EQ(layout.metadata.calibration.imu0->gyroscope_bias_sigma, 0.004);
  EXPECT_EQ(layout.metadata.calibration.imu0->accelerometer_bias_sigma, 0.06);

  SessionReader reader(layout);
  int imu = 0;
  while (auto s = reader.next()) {
    if (const auto* m = std::get_if<ImuSample>(&*s)) {
      EXPECT_EQ(m->w_B.y(), 1.0 / 3.0);  // exact: shortest round-trip formatting
      EXPECT_EQ(m->w_B.z(), -2e-17);
      ++imu;
    }
    if (const auto* g = std::get_if<GroundTruthState>(&*s)) {
      EXPECT_EQ(g->p_WB.x(), 1.0 / 7.0);
      ASSERT_TRUE(g->b_a);
      EXPECT_EQ(g->b_a->y(), 0.02);
    }
    if (const auto* f = std::get_if<CameraFrame>(&*s)) {
      const cv::Mat img = load_image(*f);
      EXPECT_EQ(img.cols, 64);
      EXPECT_EQ(img.type(), CV_8UC1);
    }
    if (const auto* n = std::get_if<NmeaSentence>(&*s)) {
      EXPECT_EQ(n->text, "$GPGGA,bad*00");
    }
  }
  EXPECT_EQ(imu, 5);
  for (StreamId id : kAllStreams) EXPECT_EQ(reader.stats(id).skipped, 0u) << folder_name(id);
}

TEST(SessionWriter, SameSamplesSameBytes) {
  TempDir a, b;
  write_some(a.path());
  write_some(b.path());
  for (const char* f :
       {"session.yaml", "imu0/data.csv", "mag0/data.csv", "gnss0/nmea.txt",
        "state_groundtruth_estimate0/data.csv", "cam0/data.csv", "cam0/data/1010000000.png"})
    EXPECT_TRUE(testing::read_file(a / f) == testing::read_file(b / f)) << f;
}

TEST(SessionWriter, WritesTheSpecHeaders) {
  TempDir dir;
  write_some(dir.path());
  const std::string imu = testing::read_file(dir / "imu0/data.csv");
  EXPECT_EQ(imu.substr(0, imu.find('\n')),
            "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
            "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]");
  const std::string nmea = testing::read_file(dir / "gnss0/nmea.txt");
  EXPECT_EQ(nmea, "1000100000 $GPGGA,bad*00\n");
}

}  // namespace
}  // namespace geoposed
