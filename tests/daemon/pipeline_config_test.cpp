// The pipeline's configuration sections: devices, calibration (inline and Kalibr files),
// origin, fusion tuning; errors name file, line and key. Read as the commands read
// them: through the one loader (app::load_configuration), which hands the pipeline its
// sections.

#include "geoposed/pipeline/pipeline_config.hpp"

#include <gtest/gtest.h>

#include <numbers>

#include "geoposed/app/configuration.hpp"
#include "geoposed/core/error.hpp"
#include "temp_dir.hpp"

namespace geoposed::pipeline {
namespace {

PipelineConfig parse_pipeline_config(const std::string& yaml, const std::filesystem::path& file) {
  return app::parse_configuration(yaml, file).pipeline;
}
PipelineConfig load_pipeline_config(const std::filesystem::path& file) {
  return app::load_configuration(file).pipeline;
}

using testing::TempDir;
using testing::write_file;

/// Expects parse to throw an InputError whose message contains `text` and names `line`.
void expect_error(const std::string& yaml, std::size_t line, const std::string& text) {
  try {
    parse_pipeline_config(yaml, "geoposed.yaml");
    ADD_FAILURE() << "no error for:\n" << yaml;
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("geoposed.yaml"), std::string::npos) << e.what();
  }
}

// A camchain.yaml as Kalibr (kalibr_calibrate_imu_camera) writes it: two cameras, keys
// in Kalibr's alphabetical order, with cam_overlaps, rostopic and T_cn_cnm1.
const char* kKalibrCamchain = R"(cam0:
  T_cam_imu:
  - [0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975]
  - [0.999557249008, 0.0149672133247, 0.025715529948, -0.064676986768]
  - [-0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949]
  - [0.0, 0.0, 0.0, 1.0]
  cam_overlaps: [1]
  camera_model: pinhole
  distortion_coeffs: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]
  distortion_model: radtan
  intrinsics: [458.654, 457.296, 367.215, 248.375]
  resolution: [752, 480]
  rostopic: /cam0/image_raw
  timeshift_cam_imu: 0.0021
cam1:
  T_cam_imu:
  - [0.0125552670891, -0.999755099723, 0.0182237714554, -0.0198435579556]
  - [0.999598781151, 0.0130119051815, 0.0251588363115, 0.0453689425024]
  - [-0.0253898008918, 0.0179005838253, 0.999517347078, 0.00786212447038]
  - [0.0, 0.0, 0.0, 1.0]
  T_cn_cnm1:
  - [0.999997256478, 0.00231206719, 0.000376008102, -0.110073808127]
  - [-0.00231713572, 0.999898048507, 0.014089835846, 0.000399121547]
  - [-0.000343393121, -0.014090668453, 0.999900662638, -0.000853702503]
  - [0.0, 0.0, 0.0, 1.0]
  cam_overlaps: [0]
  camera_model: pinhole
  distortion_coeffs: [-0.28368365, 0.07451284, -0.00010473, -3.55590700e-05]
  distortion_model: radtan
  intrinsics: [457.587, 456.134, 379.999, 255.238]
  resolution: [752, 480]
  rostopic: /cam1/image_raw
  timeshift_cam_imu: 0.0
)";

// imu.yaml as in Kalibr's results (imu0 block).
const char* kKalibrImuResult = R"(imu0:
  T_i_b:
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 0.0]
  - [0.0, 0.0, 0.0, 1.0]
  accelerometer_noise_density: 0.002
  accelerometer_random_walk: 0.0003
  gyroscope_noise_density: 0.00017
  gyroscope_random_walk: 2.0e-05
  model: calibrated
  rostopic: /imu0
  time_offset: 0.0
  update_rate: 200.0
)";

// The flat imu.yaml Kalibr takes as input.
const char* kKalibrImuInput = R"(#Accelerometers
accelerometer_noise_density: 1.86e-03   #Noise density (continuous-time)
accelerometer_random_walk:   4.33e-04   #Bias random walk

#Gyroscopes
gyroscope_noise_density:     1.87e-04   #Noise density (continuous-time)
gyroscope_random_walk:       2.66e-05   #Bias random walk

rostopic:                    /imu0      #the IMU ROS topic
update_rate:                 200.0      #Hz (for discretization of the values above)
)";

TEST(PipelineConfig, TheExampleConfigurationLoads) {
  const PipelineConfig c = load_pipeline_config(GEOPOSED_EXAMPLE_CONFIG);
  ASSERT_TRUE(c.devices.gnss0);
  EXPECT_EQ(c.devices.gnss0->baud, 115200);
  ASSERT_TRUE(c.devices.imu0);
  EXPECT_EQ(c.devices.imu0->device, "iio:device0");
  ASSERT_TRUE(c.calibration.imu0);
  EXPECT_EQ(c.calibration.imu0->gyroscope_noise_density, 1.7e-4);
  ASSERT_TRUE(c.calibration.gnss0);
  EXPECT_FALSE(c.origin);
}

TEST(PipelineConfig, EmptyFileHasNothing) {
  const PipelineConfig c = parse_pipeline_config("", "geoposed.yaml");
  EXPECT_FALSE(c.devices.gnss0 || c.devices.imu0 || c.devices.mag0 || c.devices.pps0);
  EXPECT_FALSE(c.calibration.cam0 || c.calibration.imu0 || c.origin);
}

// One file, one read: the service's sections beside the pipeline's (each module gets
// its own; the service's are checked by service::read_service_config).
TEST(PipelineConfig, ReadsDevicesAndOriginBesideTheServiceSections) {
  const PipelineConfig c = parse_pipeline_config(R"(
service: {socket: /run/x.sock, client_queue: 64}
logging: {level: debug}
devices:
  gnss0: {device: /dev/ttyACM0, baud: 115200}
  pps0: {chip: gpiochip0, line: 17, active_low: true}
  imu0: iio:device0
  mag0: {name: ak8975, sampling_frequency: 50, buffer_length: 128}
origin: {latitude_deg: 47.07, longitude_deg: 15.44, height_m: 353.8}
)",
                                                 "geoposed.yaml");
  ASSERT_TRUE(c.devices.gnss0);
  EXPECT_EQ(c.devices.gnss0->device, "/dev/ttyACM0");
  EXPECT_EQ(c.devices.gnss0->baud, 115200);
  ASSERT_TRUE(c.devices.pps0);
  EXPECT_EQ(c.devices.pps0->chip, "gpiochip0");
  EXPECT_EQ(c.devices.pps0->line, 17u);
  EXPECT_TRUE(c.devices.pps0->active_low);
  ASSERT_TRUE(c.devices.imu0);
  EXPECT_EQ(c.devices.imu0->device, "iio:device0");
  ASSERT_TRUE(c.devices.mag0);
  EXPECT_EQ(c.devices.mag0->name, "ak8975");
  EXPECT_EQ(c.devices.mag0->sampling_frequency_hz, 50);
  EXPECT_EQ(c.devices.mag0->buffer_length, 128u);
  ASSERT_TRUE(c.origin);
  EXPECT_DOUBLE_EQ(c.origin->latitude_deg, 47.07);
  EXPECT_DOUBLE_EQ(c.origin->height_m, 353.8);
}

TEST(PipelineConfig, FusionTuningChangesOnlyTheKeysGiven) {
  const PipelineConfig c = parse_pipeline_config(R"(
fusion:
  magnetometer: {enabled: false, heading_sigma_deg: 6, norm_tolerance: 0.1, inclination_tolerance_deg: 5,
                 field_from_model: false, field_prior: true, local_anomaly_uT: 4, local_anomaly_deg: 3}
  gnss: {error_correlation_s: 0, sigma_scale: 1.5}
  init: {assume_forward: true, gsf_max_sigma_deg: 10}
  history_s: 3.5
)",
                                                 "geoposed.yaml");
  fusion::EstimatorConfig e;
  const fusion::EstimatorConfig defaults = e;
  c.fusion.apply(e);
  EXPECT_FALSE(e.mag.enabled);
  EXPECT_NEAR(e.mag.noise.sigma_heading_rad, 6.0 * std::numbers::pi / 180.0, 1e-12);
  EXPECT_EQ(e.mag.max_rate_hz, defaults.mag.max_rate_hz);  // not given
  EXPECT_EQ(e.gnss.error_correlation_s, 0.0);
  EXPECT_EQ(e.gnss.sigma_scale, 1.5);
  EXPECT_EQ(e.mag.norm_tolerance, 0.1);
  EXPECT_NEAR(e.mag.inclination_tolerance_rad, 5.0 * std::numbers::pi / 180.0, 1e-12);
  EXPECT_FALSE(e.mag.field_from_model);
  EXPECT_TRUE(e.mag.field_prior);
  EXPECT_EQ(e.mag.reference.anomaly_norm_sigma_uT, 4.0);
  EXPECT_NEAR(e.mag.reference.anomaly_inclination_sigma_rad, 3.0 * std::numbers::pi / 180.0, 1e-12);
  EXPECT_EQ(e.mag.reference.model_norm_sigma_uT, defaults.mag.reference.model_norm_sigma_uT);
  EXPECT_EQ(e.gnss.velocity_sigma_mps, defaults.gnss.velocity_sigma_mps);
  EXPECT_TRUE(e.init.assume_forward);
  EXPECT_NEAR(e.init.gsf_max_sigma_rad, 10.0 * std::numbers::pi / 180.0, 1e-12);
  EXPECT_EQ(e.history_s, 3.5);
  EXPECT_EQ(e.zupt.enabled, defaults.zupt.enabled);

  expect_error("fusion:\n  magnetometer: {enabeld: false}\n", 2, "fusion.magnetometer.enabeld");
  expect_error("fusion:\n  gnss:\n    error_correlation_s: -1\n", 3,
               "fusion.gnss.error_correlation_s: must be >= 0");
  expect_error("fusion:\n  zupt: {enabled: maybe}\n", 2, "fusion.zupt.enabled");
  expect_error("fusion:\n  magnetometer: {local_anomaly_uT: -1}\n", 2,
               "fusion.magnetometer.local_anomaly_uT");
  expect_error("fusion:\n  gnss: {sigma_scale: 0}\n", 2, "fusion.gnss.sigma_scale");
  expect_error("fusion:\n  kalman: 1\n", 2, "fusion.kalman: unknown key");
}

TEST(PipelineConfig, SlamFeedbackSwitchAndItsErrors) {
  EXPECT_FALSE(parse_pipeline_config("", "geoposed.yaml").slam_feedback.enabled);
  const PipelineConfig c = parse_pipeline_config(R"(
slam:
  feedback: true
  feedback_mode: pose
  feedback_delay_s: 0.25
  feedback_period_s: 0
  feedback_sigma_deg: 2
  feedback_sigma_m: 0.2
  feedback_prior_share: 0.5
)",
                                                 "geoposed.yaml");
  EXPECT_TRUE(c.slam_feedback.enabled);
  EXPECT_EQ(c.slam_feedback.mode, SlamFeedbackMode::kPose);
  EXPECT_EQ(c.slam_feedback.delay_ns, 250'000'000);
  EXPECT_EQ(c.slam_feedback.period_ns, 0);
  EXPECT_NEAR(c.slam_feedback.orientation_sigma_rad, 2.0 * std::numbers::pi / 180.0, 1e-12);
  EXPECT_EQ(c.slam_feedback.position_sigma_m, 0.2);
  EXPECT_EQ(c.slam_feedback.prior_share, 0.5);
  EXPECT_EQ(parse_pipeline_config("slam: {feedback: true}\n", "geoposed.yaml").slam_feedback.mode,
            SlamFeedbackMode::kOrientation);

  expect_error("slam:\n  feedback: perhaps\n", 2, "slam.feedback");
  expect_error("slam:\n  feedback_mode: position\n", 2, "slam.feedback_mode: unknown mode");
  expect_error("slam:\n  feedbak: true\n", 2, "slam.feedbak: unknown key");
  expect_error("slam:\n  feedback_delay_s: 0\n", 2, "slam.feedback_delay_s");
  expect_error("slam:\n  feedback_period_s: -1\n", 2, "slam.feedback_period_s: must be >= 0");
  // Applied at t_k + D, the measurement must still be in the filter's history.
  expect_error("slam:\n  feedback: true\n  feedback_delay_s: 2.5\n", 3,
               "slam.feedback_delay_s: 2.5 s must be below fusion.history_s (2 s)");
  EXPECT_NO_THROW(parse_pipeline_config(
      "fusion: {history_s: 4}\nslam: {feedback: true, feedback_delay_s: 2.5}\n", "geoposed.yaml"));
}

TEST(PipelineConfig, SlamSwitchAndLiveQueue) {
  const PipelineConfig d = parse_pipeline_config("", "geoposed.yaml");
  EXPECT_TRUE(d.slam_enabled);
  EXPECT_EQ(d.slam_queue_frames, 8u);
  const PipelineConfig c =
      parse_pipeline_config("slam: {enabled: false, queue_frames: 3}\n", "geoposed.yaml");
  EXPECT_FALSE(c.slam_enabled);
  EXPECT_EQ(c.slam_queue_frames, 3u);
  expect_error("slam:\n  enabled: sometimes\n", 2, "slam.enabled");
  expect_error("slam:\n  queue_frames: 0\n", 2,
               "slam.queue_frames: must be a whole number from 1 to 1000");
  expect_error("slam:\n  queue_frames: 2.5\n", 2, "slam.queue_frames");
}

TEST(PipelineConfig, GnssAsPlainPathAndIioWithExplicitPaths) {
  const PipelineConfig c = parse_pipeline_config(R"(devices:
  gnss0: /dev/ttyUSB0
  imu0: {sysfs: /tmp/fake/iio:device3, dev: /tmp/fake/dev}
)",
                                                 "geoposed.yaml");
  EXPECT_EQ(c.devices.gnss0->device, "/dev/ttyUSB0");
  EXPECT_EQ(c.devices.gnss0->baud, 9600);
  EXPECT_EQ(c.devices.imu0->sysfs, "/tmp/fake/iio:device3");
  EXPECT_EQ(c.devices.imu0->dev, "/tmp/fake/dev");
}

TEST(PipelineConfig, ErrorsNameKeyAndLine) {
  expect_error("devices:\n  imu1: iio:device0\n", 2, "devices.imu1: unknown key");
  expect_error("servce:\n  socket: /x\n", 1, "servce: unknown key");
  expect_error("devices:\n  gnss0: {device: /dev/ttyACM0, baud: 1234}\n", 2,
               "devices.gnss0.baud: 1234 is not a supported rate");
  expect_error("devices:\n  gnss0: {device: ttyACM0}\n", 2, "devices.gnss0.device");
  expect_error("devices:\n  gnss0:\n    device: /dev/x\n    bad: 1\n", 4,
               "devices.gnss0.bad: unknown key");
  expect_error("devices:\n  imu0: /dev/iio:device0\n", 2, "is not an IIO device name");
  expect_error("devices:\n  imu0: {sampling_frequency: 200}\n", 2, "give device");
  expect_error("devices:\n  imu0: {device: iio:device0, sampling_frequency: -1}\n", 2,
               "devices.imu0.sampling_frequency: must be > 0");
  expect_error("devices:\n  imu0: {device: iio:device0, sampling_frequency: abc}\n", 2,
               "expected a number, got 'abc'");
  expect_error("devices:\n  pps0: {chip: gpiochip0, line: 4}\n", 2, "needs devices.gnss0");
  expect_error("devices:\n  gnss0: /dev/a\n  pps0: {chip: gpiochip0}\n", 3,
               "devices.pps0.line: missing");
  expect_error("origin: {latitude_deg: 95, longitude_deg: 0, height_m: 0}\n", 1,
               "origin.latitude_deg: must be within");
  expect_error("origin:\n  latitude_deg: 45\n  longitude_deg: 0\n", 2,
               "origin.height_m: missing");
  expect_error("calibration:\n  imu0: {gyroscope_noise_density: 1e-4}\n", 2,
               "calibration.imu0.gyroscope_random_walk: missing");
  expect_error("calibration:\n  gnss0: {p_imu_antenna: [0, 0]}\n", 2,
               "calibration.gnss0.p_imu_antenna: expected a list of 3 numbers, got 2");
  expect_error("calibration:\n  mag0: {hard_iron_sigma_uT: -1}\n", 2,
               "calibration.mag0.hard_iron_sigma_uT: must be > 0");
  expect_error("calibration:\n  imu0: {gyroscope_noise_density: 1e-4, gyroscope_random_walk: 1e-5, "
               "accelerometer_noise_density: 1e-3, accelerometer_random_walk: 1e-4,\n"
               "    gyroscope_bias_sigma: 0}\n",
               3, "calibration.imu0.gyroscope_bias_sigma: 0 is out of range");
  expect_error("calibration:\n  mag0: {hard_iron: 1}\n", 2,
               "calibration.mag0.hard_iron: unknown key");
  // One key for one fact: the filter section no longer takes the sensor's calibration.
  expect_error("fusion:\n  magnetometer: {hard_iron_sigma_uT: 2}\n", 2,
               "fusion.magnetometer.hard_iron_sigma_uT: moved to "
               "calibration.mag0.hard_iron_sigma_uT");
  expect_error("devices: [1, 2]\n", 1, "devices: expected a mapping");
  try {  // YAML syntax errors: an InputError naming the file and a line
    parse_pipeline_config("devices:\n  gnss0: {device: /dev/a\n", "geoposed.yaml");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "geoposed.yaml");
    EXPECT_GE(e.line(), 2u) << e.what();
  }
}

TEST(PipelineConfig, CameraDeviceAsPathOrMapping) {
  PipelineConfig c = parse_pipeline_config("devices:\n  cam0: /dev/video0\n", "geoposed.yaml");
  ASSERT_TRUE(c.devices.cam0);
  EXPECT_EQ(c.devices.cam0->device, "/dev/video0");
  EXPECT_EQ(c.devices.cam0->format, "");
  EXPECT_EQ(c.devices.cam0->width, 0);
  EXPECT_EQ(c.devices.cam0->buffers, 4u);
  EXPECT_FALSE(c.devices.cam0->exposure_ms);
  c = parse_pipeline_config(R"(devices:
  cam0:
    device: /dev/v4l/by-id/usb-Cam-video-index0
    format: mjpg
    width: 640
    height: 480
    rate_hz: 30
    buffers: 6
    exposure_ms: 8
)",
                            "geoposed.yaml");
  ASSERT_TRUE(c.devices.cam0);
  EXPECT_EQ(c.devices.cam0->device, "/dev/v4l/by-id/usb-Cam-video-index0");
  EXPECT_EQ(c.devices.cam0->format, "MJPEG");
  EXPECT_EQ(c.devices.cam0->width, 640);
  EXPECT_EQ(c.devices.cam0->height, 480);
  EXPECT_DOUBLE_EQ(c.devices.cam0->rate_hz, 30);
  EXPECT_EQ(c.devices.cam0->buffers, 6u);
  EXPECT_DOUBLE_EQ(*c.devices.cam0->exposure_ms, 8);
}

TEST(PipelineConfig, CameraDeviceErrorsNameKeyAndLine) {
  expect_error("devices:\n  cam0: video0\n", 2, "devices.cam0.device: must be an absolute path");
  expect_error("devices:\n  cam0: {device: /dev/video0, format: RGB3}\n", 2,
               "devices.cam0.format: 'RGB3' is not GREY, YUYV or MJPEG");
  expect_error("devices:\n  cam0: {device: /dev/video0, width: 640}\n", 2,
               "devices.cam0: give width and height together");
  expect_error("devices:\n  cam0:\n    device: /dev/video0\n    buffers: 1\n", 4,
               "devices.cam0.buffers");
  expect_error("devices:\n  cam0:\n    device: /dev/video0\n    fps: 30\n", 4,
               "devices.cam0.fps: unknown key");
  expect_error("devices:\n  cam0: {device: /dev/video0, rate_hz: 0}\n", 2,
               "devices.cam0.rate_hz: must be > 0");
}

TEST(PipelineConfig, InlineCalibrationWithSessionKeys) {
  const PipelineConfig c = parse_pipeline_config(R"(calibration:
  cam0:
    camera_model: pinhole
    intrinsics: [500, 501, 319.5, 239.5]
    distortion_model: equidistant
    distortion_coeffs: [0.1, 0.01, 0.001, 0.0001]
    resolution: [640, 480]
    T_cam_imu:
      - [0, -1, 0, 0.01]
      - [0, 0, -1, 0.02]
      - [1, 0, 0, 0.03]
      - [0, 0, 0, 1]
    timeshift_cam_imu: -0.004
    rate_hz: 20
  imu0:
    update_rate: 400
    gyroscope_noise_density: 1.0e-4
    gyroscope_random_walk: 1.0e-5
    accelerometer_noise_density: 1.0e-3
    accelerometer_random_walk: 1.0e-4
    gyroscope_bias_sigma: 0.003
    accelerometer_bias_sigma: 0.02
  gnss0: {p_imu_antenna: [0.1, 0.2, 0.3]}
  mag0: {declination_deg: 4.5, hard_iron_sigma_uT: 2}
)",
                                                 "geoposed.yaml");
  ASSERT_TRUE(c.calibration.cam0);
  const CameraCalibration& cam = *c.calibration.cam0;
  EXPECT_EQ(cam.fv, 501);
  EXPECT_EQ(cam.distortion_model, DistortionModel::kEquidistant);
  ASSERT_EQ(cam.distortion_coeffs.size(), 4u);
  EXPECT_EQ(cam.distortion_coeffs[3], 0.0001);
  EXPECT_EQ(cam.width, 640);
  EXPECT_NEAR(cam.T_cam_imu.translation().z(), 0.03, 1e-15);
  EXPECT_NEAR(cam.T_cam_imu.linear()(0, 1), -1.0, 1e-12);
  EXPECT_EQ(cam.timeshift_cam_imu_s, -0.004);
  EXPECT_EQ(cam.rate_hz, 20);
  ASSERT_TRUE(c.calibration.imu0);
  EXPECT_EQ(c.calibration.imu0->update_rate_hz, 400);
  EXPECT_EQ(c.calibration.imu0->accelerometer_random_walk, 1.0e-4);
  // A calibrated IMU says how well (the filter's bias priors).
  EXPECT_EQ(c.calibration.imu0->gyroscope_bias_sigma, 0.003);
  EXPECT_EQ(c.calibration.imu0->accelerometer_bias_sigma, 0.02);
  ASSERT_TRUE(c.calibration.gnss0);
  EXPECT_EQ(c.calibration.gnss0->p_imu_antenna, Eigen::Vector3d(0.1, 0.2, 0.3));
  ASSERT_TRUE(c.calibration.mag0 && c.calibration.mag0->declination_deg);
  EXPECT_EQ(*c.calibration.mag0->declination_deg, 4.5);
  // A calibrated sensor says so with session.yaml's key (its heading is used at once).
  ASSERT_TRUE(c.calibration.mag0->hard_iron_sigma_uT);
  EXPECT_EQ(*c.calibration.mag0->hard_iron_sigma_uT, 2.0);
}

TEST(PipelineConfig, InlineCameraErrors) {
  expect_error(R"(calibration:
  cam0:
    intrinsics: [500, 500, 320, 240]
    resolution: [640, 480]
    camera_model: omni
)",
               5, "calibration.cam0.camera_model: only 'pinhole'");
  expect_error(R"(calibration:
  cam0:
    intrinsics: [500, 500, 320, 240]
    resolution: [640, 480]
    T_cam_imu: [[1, 0, 0, 0], [0, 2, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
)",
               5, "calibration.cam0.T_cam_imu: not a rigid transform");
  expect_error(R"(calibration:
  cam0:
    intrinsics: [500, 500, 320, 240]
    resolution: [640, 480]
    distortion_model: radtan
    distortion_coeffs: [0.1, 0.2]
    T_cam_imu: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
)",
               6, "must have 4 numbers for radtan");
  expect_error(R"(calibration:
  cam0:
    intrinsics: [500, 500, 320, 240]
    resolution: [640, 480]
    T_cam_imu: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
    rostopc: /cam0
)",
               6, "calibration.cam0.rostopc: unknown key");
}

TEST(PipelineConfig, KalibrCamchainAndImuResultFiles) {
  TempDir dir;
  write_file(dir / "kalibr/camchain-imucam.yaml", kKalibrCamchain);
  write_file(dir / "kalibr/imu.yaml", kKalibrImuResult);
  // Relative paths are relative to the configuration file's folder.
  write_file(dir / "geoposed.yaml",
             "calibration:\n  camchain: kalibr/camchain-imucam.yaml\n  imu: " +
                 (dir / "kalibr/imu.yaml").string() + "\n  gnss0: {p_imu_antenna: [0, 0, 0.05]}\n");
  const PipelineConfig c = load_pipeline_config(dir / "geoposed.yaml");
  ASSERT_TRUE(c.calibration.cam0);
  const CameraCalibration& cam = *c.calibration.cam0;  // cam0, not cam1
  EXPECT_EQ(cam.fu, 458.654);
  EXPECT_EQ(cam.pv, 248.375);
  EXPECT_EQ(cam.width, 752);
  EXPECT_EQ(cam.height, 480);
  EXPECT_EQ(cam.distortion_model, DistortionModel::kRadTan);
  ASSERT_EQ(cam.distortion_coeffs.size(), 4u);
  EXPECT_EQ(cam.distortion_coeffs[0], -0.28340811);
  EXPECT_EQ(cam.timeshift_cam_imu_s, 0.0021);
  EXPECT_NEAR(cam.T_cam_imu.translation().x(), -0.0216401454975, 1e-15);
  EXPECT_NEAR(cam.T_cam_imu.linear()(1, 0), 0.999557249008, 1e-6);  // re-orthonormalised
  ASSERT_TRUE(c.calibration.imu0);
  EXPECT_EQ(c.calibration.imu0->accelerometer_noise_density, 0.002);
  EXPECT_EQ(c.calibration.imu0->accelerometer_random_walk, 0.0003);
  EXPECT_EQ(c.calibration.imu0->gyroscope_noise_density, 0.00017);
  EXPECT_EQ(c.calibration.imu0->gyroscope_random_walk, 2.0e-05);
  EXPECT_EQ(c.calibration.imu0->update_rate_hz, 200.0);
  ASSERT_TRUE(c.calibration.gnss0);
}

TEST(PipelineConfig, KalibrFlatImuInputFile) {
  TempDir dir;
  write_file(dir / "imu.yaml", kKalibrImuInput);
  write_file(dir / "geoposed.yaml", "calibration: {imu: imu.yaml}\n");
  const PipelineConfig c = load_pipeline_config(dir / "geoposed.yaml");
  ASSERT_TRUE(c.calibration.imu0);
  EXPECT_EQ(c.calibration.imu0->accelerometer_noise_density, 1.86e-03);
  EXPECT_EQ(c.calibration.imu0->gyroscope_random_walk, 2.66e-05);
  EXPECT_EQ(c.calibration.imu0->update_rate_hz, 200.0);
}

TEST(PipelineConfig, KalibrFileErrorsNameThatFile) {
  TempDir dir;
  write_file(dir / "camchain.yaml", "cam0:\n  camera_model: pinhole\n  intrinsics: [1, 2, 3]\n");
  write_file(dir / "geoposed.yaml", "calibration: {camchain: camchain.yaml}\n");
  try {
    load_pipeline_config(dir / "geoposed.yaml");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), dir / "camchain.yaml");
    EXPECT_EQ(e.line(), 3u);
    EXPECT_NE(std::string(e.what()).find("cam0.intrinsics: expected a list of 4 numbers, got 3"), std::string::npos)
        << e.what();
  }
  write_file(dir / "geoposed.yaml", "calibration: {imu: missing.yaml}\n");
  EXPECT_THROW(load_pipeline_config(dir / "geoposed.yaml"), InputError);
  // A block given both ways is ambiguous.
  write_file(dir / "imu.yaml", kKalibrImuInput);
  write_file(dir / "geoposed.yaml",
             "calibration:\n  imu: imu.yaml\n  imu0: {gyroscope_noise_density: 1}\n");
  try {
    load_pipeline_config(dir / "geoposed.yaml");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("calibration.imu0 is given too"), std::string::npos)
        << e.what();
  }
}

TEST(PipelineConfig, MergeLetsTheSessionWin) {
  SessionCalibration session, config;
  session.imu0 = ImuNoiseModel{0, 1e-4, 1e-5, 1e-3, 1e-4, {}, {}};  // no update rate
  session.mag0 = MagCalibration{};                          // no declination
  session.gnss0 = GnssCalibration{Eigen::Vector3d(0, 0, 1)};
  config.imu0 = ImuNoiseModel{400, 9, 9, 9, 9, 0.001, 0.01};  // the session declares none
  config.mag0 = MagCalibration{3.0, 2.0};  // hard iron 2 uT: the session does not say it
  config.gnss0 = GnssCalibration{Eigen::Vector3d(5, 5, 5)};
  config.cam0 = CameraCalibration{};
  config.cam0->fu = 123;
  const SessionCalibration m = merge_calibration(session, config);
  EXPECT_EQ(m.imu0->gyroscope_noise_density, 1e-4);  // the session's
  EXPECT_EQ(m.imu0->update_rate_hz, 400);            // the session had none
  EXPECT_EQ(m.imu0->gyroscope_bias_sigma, 0.001);    // nor a bias spread
  EXPECT_EQ(m.imu0->accelerometer_bias_sigma, 0.01);
  EXPECT_EQ(m.gnss0->p_imu_antenna, Eigen::Vector3d(0, 0, 1));
  EXPECT_EQ(*m.mag0->declination_deg, 3.0);
  ASSERT_TRUE(m.mag0->hard_iron_sigma_uT);
  EXPECT_EQ(*m.mag0->hard_iron_sigma_uT, 2.0);
  ASSERT_TRUE(m.cam0);  // a block only the configuration has
  EXPECT_EQ(m.cam0->fu, 123);
}

// Found by tests/fuzz (config): YAML allows a mapping or a list as a key; yaml-cpp then
// threw BadConversion out of the loader. Now it is an InputError naming the line.
TEST(PipelineConfig, AKeyThatIsNotANameIsAnErrorNamingItsLine) {
  expect_error("origin: {latitude_deg: 47, longitude_deg: 15, height_m: 1}\n{level: debug}: 1\n",
               2, "a key must be a name");
  expect_error("fusion:\n  ? [a, b]\n  : 1\n", 2, "a key must be a name");
  // A scalar where a mapping of required keys belongs (yaml-cpp's BadSubscript before).
  expect_error("origin: 47.07\n", 1, "origin");
}

// Found by tests/fuzz (config, libFuzzer): `imu: !tag` is an empty path, and the
// loader tried to read the file "" (an InputError naming no file, no line).
TEST(PipelineConfig, AnEmptyKalibrFileNameIsAnErrorNamingTheKey) {
  expect_error("calibration:\n  imu: !tag\n", 2, "calibration.imu: must name a Kalibr file");
  expect_error("calibration:\n  camchain: \"\"\n", 2, "calibration.camchain: must name");
}

// Found by tests/fuzz (session_yaml, the same code here): a resolution too large for an
// int was cast to one (undefined behaviour, UBSan's report).
TEST(PipelineConfig, AResolutionOutOfRangeIsAnError) {
  for (const char* res : {"[752, 4.8e123]", "[752.5, 480]", "[0, 480]", "[65536, 480]"})
    expect_error(std::string("calibration:\n  cam0:\n    resolution: ") + res + "\n", 3,
                 "resolution: must be two whole numbers from 1 to 65535");
}

}  // namespace
}  // namespace geoposed::pipeline
