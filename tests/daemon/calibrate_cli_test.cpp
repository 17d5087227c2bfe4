// `geoposed calibrate camera` as a user runs it (../shared/spec/cli.md): the real executable
// on OpenCV's sample views (opencv-doc), its JSON summary, the camchain.yaml read back by
// the configuration loader (calibration.camchain) and by the session reader (session.yaml
// cam0), and its errors.

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "geoposed/app/configuration.hpp"
#include "geoposed/core/session.hpp"
#include "opencv_samples.hpp"
#include "run.hpp"
#include "temp_dir.hpp"

namespace geoposed {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::read_file;
using testing::run;
using testing::TempDir;
using testing::write_file;

std::vector<std::string> opencv_left_views() {
  std::vector<std::string> files;
  for (const fs::path& p : testing::opencv_left_views()) files.push_back(p.string());
  return files;
}

std::vector<std::string> command(const std::vector<std::string>& images,
                                 const std::vector<std::string>& options) {
  std::vector<std::string> argv{GEOPOSED_BINARY, "calibrate", "camera"};
  argv.insert(argv.end(), images.begin(), images.end());
  argv.insert(argv.end(), options.begin(), options.end());
  return argv;
}

/// A flat grey 8-bit PGM (no board in it).
void write_blank_pgm(const fs::path& file) {
  std::string pgm = "P5\n64 48\n255\n";
  pgm.append(64 * 48, static_cast<char>(128));
  write_file(file, pgm);
}

TEST(CalibrateCameraCli, OpenCvSampleViewsGiveACamchainThatTheReadersReadBack) {
  const auto images = opencv_left_views();
  ASSERT_FALSE(images.empty()) << testing::kOpenCvSamplesDir
                               << " has no left01..left14.jpg: scripts/setup installs opencv-doc";
  TempDir dir;
  const fs::path out = dir / "camchain.yaml";
  const auto r = run(command(images, {"--board", "9x6", "--square", "0.025", "--out", out.string()}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["model"], "pinhole-radtan");
  const double rms = j["rms_px"].get<double>();
  EXPECT_GT(rms, 0.0);
  EXPECT_LT(rms, 0.5);
  const int used = j["images_used"].get<int>();
  EXPECT_GE(used, 12);
  EXPECT_EQ(used + static_cast<int>(j["images_rejected"].size()), 13);
  ASSERT_EQ(j["per_image"].size(), 13u);
  for (const auto& v : j["per_image"]) {
    EXPECT_TRUE(v.contains("rms_px")) << v;
    if (!v["used"].get<bool>()) {
      EXPECT_NE(r.err.find(v["image"].get<std::string>()), std::string::npos);
    }
  }
  EXPECT_EQ(j["resolution"], json::array({640, 480}));
  ASSERT_EQ(j["intrinsics"].size(), 4u);
  ASSERT_EQ(j["distortion_coeffs"].size(), 4u);
  EXPECT_EQ(j["distortion_model"], "radtan");

  // Read back through the configuration loader: calibration.camchain.
  write_file(dir / "geoposed.yaml", "calibration:\n  camchain: camchain.yaml\n");
  const auto config = app::load_configuration(dir / "geoposed.yaml");
  ASSERT_TRUE(config.pipeline.calibration.cam0);
  const CameraCalibration& c = *config.pipeline.calibration.cam0;
  EXPECT_EQ(c.fu, j["intrinsics"][0].get<double>());  // printed exactly, read back exactly
  EXPECT_EQ(c.fv, j["intrinsics"][1].get<double>());
  EXPECT_EQ(c.pu, j["intrinsics"][2].get<double>());
  EXPECT_EQ(c.pv, j["intrinsics"][3].get<double>());
  EXPECT_EQ(c.distortion_model, DistortionModel::kRadTan);
  ASSERT_EQ(c.distortion_coeffs.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i)
    EXPECT_EQ(c.distortion_coeffs[i], j["distortion_coeffs"][i].get<double>());
  EXPECT_EQ(c.width, 640);
  EXPECT_EQ(c.height, 480);
  EXPECT_TRUE(c.T_cam_imu.isApprox(Eigen::Isometry3d::Identity()));

  // And as session.yaml's cam0 (the same Kalibr keys).
  const fs::path session = dir / "session";
  write_file(session / "session.yaml", "format: geoposed-session\nversion: 1\n" + read_file(out));
  const SessionLayout layout = open_session(session);
  ASSERT_TRUE(layout.metadata.calibration.cam0);
  EXPECT_EQ(layout.metadata.calibration.cam0->fu, c.fu);
  EXPECT_EQ(layout.metadata.calibration.cam0->distortion_coeffs, c.distortion_coeffs);

  // pinhole-equi on the same views: the equidistant model, read back too.
  const fs::path equi = dir / "equi.yaml";
  const auto e = run(command(images, {"--board", "9x6", "--square", "0.025", "--model", "pinhole-equi",
                                      "--out", equi.string()}));
  ASSERT_EQ(e.exit_code, 0) << e.err;
  const json je = json::parse(e.out);
  EXPECT_EQ(je["distortion_model"], "equidistant");
  EXPECT_LT(je["rms_px"].get<double>(), 0.6);
  write_file(dir / "equi-config.yaml", "calibration: {camchain: equi.yaml}\n");
  const auto ce = app::load_configuration(dir / "equi-config.yaml");
  ASSERT_TRUE(ce.pipeline.calibration.cam0);
  EXPECT_EQ(ce.pipeline.calibration.cam0->distortion_model, DistortionModel::kEquidistant);
  EXPECT_EQ(ce.pipeline.calibration.cam0->fu, je["intrinsics"][0].get<double>());
}

TEST(CalibrateCameraCli, NoBoardAnywhereIsAnErrorNamingTheImages) {
  TempDir dir;
  std::vector<std::string> images;
  for (int i = 0; i < 5; ++i) {
    images.push_back((dir / fmt::format("blank{}.pgm", i)).string());
    write_blank_pgm(images.back());
  }
  const fs::path out = dir / "camchain.yaml";
  const auto r = run(command(images, {"--board", "9x6", "--square", "0.025", "--out", out.string()}));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("0 of 5 images usable, need at least 4"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("blank3.pgm: no 9x6 checkerboard found"), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_FALSE(fs::exists(out));
}

TEST(CalibrateCameraCli, AnUnreadableOrMissingImageIsAnErrorNamingIt) {
  TempDir dir;
  write_blank_pgm(dir / "ok.pgm");
  write_file(dir / "junk.png", "this is not a PNG\n");
  const auto r = run(command({(dir / "ok.pgm").string(), (dir / "junk.png").string()},
                             {"--board", "9x6", "--square", "0.025", "--out", (dir / "c.yaml").string()}));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find((dir / "junk.png").string() + ": cannot be read as an image"), std::string::npos)
      << r.err;
  const auto missing = run(command({(dir / "nope.png").string()},
                                   {"--board", "9x6", "--square", "0.025", "--out", (dir / "c.yaml").string()}));
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("nope.png: no such file"), std::string::npos) << missing.err;
  EXPECT_FALSE(fs::exists(dir / "c.yaml"));
}

TEST(CalibrateCameraCli, BadOptionsAreUsageErrorsNamingTheOption) {
  TempDir dir;
  write_blank_pgm(dir / "a.pgm");
  const std::string img = (dir / "a.pgm").string(), out = (dir / "c.yaml").string();
  for (const char* board : {"9by6", "9x", "1x6", "0x0"}) {
    const auto r = run(command({img}, {"--board", board, "--square", "0.025", "--out", out}));
    EXPECT_EQ(r.exit_code, 2) << board;
    EXPECT_NE(r.err.find(fmt::format("--board: '{}' is not COLSxROWS", board)), std::string::npos)
        << r.err;
  }
  const auto square = run(command({img}, {"--board", "9x6", "--square", "-1", "--out", out}));
  EXPECT_EQ(square.exit_code, 2);
  EXPECT_NE(square.err.find("--square"), std::string::npos) << square.err;
  const auto model = run(command({img}, {"--board", "9x6", "--square", "0.02", "--model", "omni", "--out", out}));
  EXPECT_EQ(model.exit_code, 2);
  EXPECT_NE(model.err.find("--model"), std::string::npos) << model.err;
  const auto no_out = run(command({img}, {"--board", "9x6", "--square", "0.02"}));
  EXPECT_EQ(no_out.exit_code, 2);
  EXPECT_NE(no_out.err.find("--out"), std::string::npos) << no_out.err;
  const auto no_images = run({GEOPOSED_BINARY, "calibrate", "camera", "--board", "9x6", "--square", "0.02", "--out", out});
  EXPECT_EQ(no_images.exit_code, 2);
  EXPECT_NE(no_images.err.find("IMAGES"), std::string::npos) << no_images.err;
}

}  // namespace
}  // namespace geoposed
