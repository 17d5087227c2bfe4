// A COLMAP sparse model as the bench's reference: text and binary models written here
// from known camera poses read back as T_W_C, and the errors named by file and line (or
// record); through the CLI, a Sim(3)-transformed estimate against the model.

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "geoposed/bench/colmap_model.hpp"
#include "geoposed/core/error.hpp"
#include "geoposed/core/tum.hpp"
#include "run.hpp"
#include "temp_dir.hpp"

namespace geoposed::bench {
namespace {

using geoposed::testing::TempDir;
using geoposed::testing::write_file;

std::vector<StampedPose> camera_poses() {
  std::vector<StampedPose> out;
  for (int k = 0; k < 8; ++k) {
    Pose T_W_C;
    T_W_C.q = Eigen::Quaterniond(Eigen::AngleAxisd(0.3 * k, Eigen::Vector3d(0.2, 1, 0.1).normalized()));
    T_W_C.p = {1.5 * k, std::sin(k), 0.2 * k * k};
    out.push_back({1'403'636'579'000'000'000 + k * 50'000'000LL, T_W_C});
  }
  return out;
}

// COLMAP's image pose: q_CW (w first), t_CW = -R_CW p_WC.
void cw(const Pose& T_W_C, double q[4], double t[3]) {
  const Eigen::Quaterniond q_CW = T_W_C.q.conjugate();
  const Eigen::Vector3d t_CW = -(q_CW * T_W_C.p);
  q[0] = q_CW.w(), q[1] = q_CW.x(), q[2] = q_CW.y(), q[3] = q_CW.z();
  t[0] = t_CW.x(), t[1] = t_CW.y(), t[2] = t_CW.z();
}

void write_text_model(const std::filesystem::path& dir, const std::vector<StampedPose>& poses) {
  std::filesystem::create_directories(dir);
  write_file(dir / "cameras.txt",
             "# Camera list with one line of data per camera:\n"
             "1 PINHOLE 752 480 458.654 457.296 367.215 248.375\n");
  std::string images = "# Image list with two lines of data per image:\n";
  // Out of time order (COLMAP orders by IMAGE_ID), in a subfolder, one without points.
  for (std::size_t i = poses.size(); i-- > 0;) {
    double q[4], t[3];
    cw(poses[i].pose, q, t);
    char row[400];
    std::snprintf(row, sizeof row, "%zu %.17g %.17g %.17g %.17g %.17g %.17g %.17g 1 data/%lld.png\n",
                  i + 1, q[0], q[1], q[2], q[3], t[0], t[1], t[2],
                  static_cast<long long>(poses[i].t_ns));
    images += row;
    images += i % 2 ? "\n" : "10.5 20.25 7 30 40 -1\n";
  }
  write_file(dir / "images.txt", images);
  write_file(dir / "points3D.txt", "# empty\n");
}

template <typename T>
void put(std::string& b, T v) {
  b.append(reinterpret_cast<const char*>(&v), sizeof v);
}

void write_binary_model(const std::filesystem::path& dir, const std::vector<StampedPose>& poses,
                        std::int32_t model_id = 1) {
  std::filesystem::create_directories(dir);
  std::string cams;
  put<std::uint64_t>(cams, 1);
  put<std::uint32_t>(cams, 3);
  put<std::int32_t>(cams, model_id);
  put<std::uint64_t>(cams, 752);
  put<std::uint64_t>(cams, 480);
  for (double p : {458.654, 457.296, 367.215, 248.375}) put(cams, p);
  write_file(dir / "cameras.bin", cams);
  std::string im;
  put<std::uint64_t>(im, poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) {
    double q[4], t[3];
    cw(poses[i].pose, q, t);
    put<std::uint32_t>(im, static_cast<std::uint32_t>(i + 7));
    for (double x : q) put(im, x);
    for (double x : t) put(im, x);
    put<std::uint32_t>(im, 3);
    im += std::to_string(poses[i].t_ns) + ".png";
    im.push_back('\0');
    put<std::uint64_t>(im, i % 2);
    if (i % 2) {
      put(im, 1.0);
      put(im, 2.0);
      put<std::int64_t>(im, -1);
    }
  }
  write_file(dir / "images.bin", im);
}

void expect_same(const TumTrajectory& t, const std::vector<StampedPose>& poses) {
  ASSERT_EQ(t.poses.size(), poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) {
    EXPECT_EQ(t.poses[i].t_ns, poses[i].t_ns);
    EXPECT_LT((t.poses[i].pose.p - poses[i].pose.p).norm(), 1e-12) << i;
    EXPECT_LT(t.poses[i].pose.q.angularDistance(poses[i].pose.q), 1e-12) << i;
  }
}

std::string error_of(const std::filesystem::path& dir) {
  try {
    read_colmap_model(dir);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ColmapModel, TextAndBinaryGiveTheCameraPoses) {
  TempDir dir;
  const auto poses = camera_poses();
  write_text_model(dir / "txt", poses);
  const TumTrajectory t = read_colmap_model(dir / "txt");
  expect_same(t, poses);
  EXPECT_EQ(t.file, dir / "txt/images.txt");
  EXPECT_EQ(t.lines.front(), 16u);  // the first in time is the last image (line 16)
  write_binary_model(dir / "bin", poses);
  expect_same(read_colmap_model(dir / "bin"), poses);
}

TEST(ColmapModel, ErrorsNameFileAndLine) {
  TempDir dir;
  const auto poses = camera_poses();
  const auto m = dir / "m";
  write_text_model(m, poses);
  const std::string images = (m / "images.txt").string(), cameras = (m / "cameras.txt").string();

  write_file(m / "cameras.txt", "1 PINHOLE_X 752 480 1 2 3 4\n");
  std::string e = error_of(m);
  EXPECT_NE(e.find(cameras + ":1: unknown camera model 'PINHOLE_X'"), std::string::npos) << e;
  write_file(m / "cameras.txt", "1 OPENCV 752 480 1 2 3 4\n");
  e = error_of(m);
  EXPECT_NE(e.find(cameras + ":1: OPENCV has 8 parameters"), std::string::npos) << e;
  write_file(m / "cameras.txt", "2 PINHOLE 752 480 1 2 3 4\n");
  e = error_of(m);
  EXPECT_NE(e.find(images + ":2: CAMERA_ID 1 is not in"), std::string::npos) << e;
  std::filesystem::remove(m / "cameras.txt");
  EXPECT_NE(error_of(m).find("cameras.txt: missing"), std::string::npos);
  write_file(m / "cameras.txt", "1 PINHOLE 752 480 1 2 3 4\n");

  write_file(m / "images.txt", "1 1 0 0 0 0 0 0 1 frame_a.png\n\n");
  e = error_of(m);
  EXPECT_NE(e.find(images + ":1: NAME 'frame_a.png' does not carry a timestamp"), std::string::npos)
      << e;
  write_file(m / "images.txt", "# c\n1 nan 0 0 0 0 0 0 1 5.png\n\n");
  e = error_of(m);
  EXPECT_NE(e.find(images + ":2: QW 'nan' is not a finite number"), std::string::npos) << e;
  write_file(m / "images.txt", "1 1 0 0 0 0 0 1 5.png\n\n");
  EXPECT_NE(error_of(m).find(images + ":1: expected IMAGE_ID"), std::string::npos);
  write_file(m / "images.txt", "1 1 0 0 0 0 0 0 1 5.png\n\n2 1 0 0 0 1 0 0 1 x/5.png\n\n");
  e = error_of(m);
  EXPECT_NE(e.find(images + ":3: this image has the timestamp of line 1"), std::string::npos) << e;
  // Found by fuzz.reference: q_CW near the double range is a rotation (it overflowed to a
  // zero quaternion); a camera centre that overflows is an error, not an infinite pose.
  write_file(m / "images.txt", "1 1e200 0 0 1e200 0 0 0 1 5.png\n\n");
  EXPECT_NEAR(read_colmap_model(m).poses[0].pose.q.norm(), 1.0, 1e-12);
  write_file(m / "images.txt", "1 0.9238795 0 0 0.3826834 1.7e308 -1.7e308 0 1 5.png\n\n");
  e = error_of(m);
  EXPECT_NE(e.find(images + ":1: the camera centre is not finite"), std::string::npos) << e;
  write_file(m / "images.txt", "# nothing registered\n");
  EXPECT_NE(error_of(m).find("no registered images"), std::string::npos);
  std::filesystem::remove(m / "images.txt");
  EXPECT_NE(error_of(m).find("no images.txt or images.bin"), std::string::npos);

  const auto b = dir / "b";
  write_binary_model(b, poses, 42);
  e = error_of(b);
  EXPECT_NE(e.find((b / "cameras.bin").string() + ": byte "), std::string::npos) << e;
  EXPECT_NE(e.find("unknown camera model id 42"), std::string::npos) << e;
  write_binary_model(b, poses);
  std::string bytes = geoposed::testing::read_file(b / "images.bin");
  write_file(b / "images.bin", bytes.substr(0, bytes.size() - 30));
  e = error_of(b);
  EXPECT_NE(e.find((b / "images.bin").string() + ": byte "), std::string::npos) << e;
  EXPECT_NE(e.find("image record 8 of 8"), std::string::npos) << e;
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;
  write_file(b / "images.bin", std::string("\xff\xff\xff\xff\xff\xff\xff\x7f", 8));
  EXPECT_NE(error_of(b).find("cannot fit"), std::string::npos);
}

TEST(ColmapModel, BenchAgainstAModelThroughTheCli) {
  TempDir dir;
  const auto poses = camera_poses();
  write_binary_model(dir / "sparse/0", poses);
  // The estimate: the model's poses in another frame at another scale.
  const Eigen::Quaterniond R(Eigen::AngleAxisd(0.8, Eigen::Vector3d::UnitZ()));
  std::vector<StampedPose> est;
  for (const StampedPose& p : poses)
    est.push_back({p.t_ns, Pose{R * p.pose.q, 3.0 * (R * p.pose.p) + Eigen::Vector3d(10, 20, 5)}});
  write_tum(dir / "camera.tum", est);
  const auto r = geoposed::testing::run({GEOPOSED_BINARY, "bench", "--estimate",
                                         (dir / "camera.tum").string(), "--reference",
                                         (dir / "sparse/0").string(), "--align", "sim3",
                                         "--format", "json", "--rpe-distances", "1"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["matched"], 8);
  EXPECT_LT(j["ate"]["max_m"].get<double>(), 1e-6);
  EXPECT_LT(j["rotation"]["max_deg"].get<double>(), 1e-6);
  EXPECT_NEAR(j["alignment"]["scale"].get<double>(), 1.0 / 3.0, 1e-9);
  const auto none = geoposed::testing::run({GEOPOSED_BINARY, "bench", "--estimate",
                                            (dir / "camera.tum").string(), "--reference",
                                            (dir / "sparse/0").string()});
  EXPECT_EQ(none.exit_code, 0) << none.err;
  EXPECT_NE(none.out.find("COLMAP model"), std::string::npos) << none.out;
  std::filesystem::remove(dir / "sparse/0/cameras.bin");
  const auto bad = geoposed::testing::run({GEOPOSED_BINARY, "bench", "--estimate",
                                           (dir / "camera.tum").string(), "--reference",
                                           (dir / "sparse/0").string()});
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("cameras.bin: missing"), std::string::npos) << bad.err;
}

}  // namespace
}  // namespace geoposed::bench
