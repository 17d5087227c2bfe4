// Fuzz harness: the reference trajectories `geoposed bench --estimate/--reference` reads
// from outside tools: a TUM file (evo, ORB-SLAM, anyone's) and a COLMAP sparse model
// (text or binary, as COLMAP writes it or as a crashed run leaves it).
//
// Input layout: byte 0 chooses the file the rest replaces: 0 a TUM file; in a COLMAP
// model whose other file is a fixed, valid one: 1 images.txt, 2 cameras.txt, 3 images.bin,
// 4 cameras.bin. Invariants: the reader either throws InputError or returns a trajectory
// that keeps TumTrajectory's invariants (at least one pose, strictly increasing
// timestamps, finite values, unit quaternions, one line number per pose).

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "fuzz_target.hpp"
#include "geoposed/bench/colmap_model.hpp"
#include "geoposed/bench/tum_checked.hpp"
#include "geoposed/core/error.hpp"

using namespace geoposed;
namespace fs = std::filesystem;

namespace {

template <typename T>
void put(std::string& b, T v) {
  b.append(reinterpret_cast<const char*>(&v), sizeof v);
}

/// A valid cameras.bin: camera 1, PINHOLE (model 1), 752x480.
std::string cameras_bin() {
  std::string b;
  put<std::uint64_t>(b, 1);
  put<std::uint32_t>(b, 1);
  put<std::int32_t>(b, 1);
  put<std::uint64_t>(b, 752);
  put<std::uint64_t>(b, 480);
  for (double p : {458.654, 457.296, 367.215, 248.375}) put(b, p);
  return b;
}

/// A valid images.bin: one image of camera 1 at the identity, no points.
std::string images_bin() {
  std::string b;
  put<std::uint64_t>(b, 1);
  put<std::uint32_t>(b, 1);
  for (double x : {1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0}) put(b, x);
  put<std::uint32_t>(b, 1);
  b += "1403636579000000000.png";
  b.push_back('\0');
  put<std::uint64_t>(b, 0);
  return b;
}

void write(const fs::path& file, std::string_view bytes) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

/// The scratch files: a TUM file and two model folders (text, binary) with valid files.
struct Scratch {
  fs::path root = fuzz_scratch_dir("fuzz-reference");
  fs::path tum = root / "estimate.tum";
  fs::path text = root / "text";
  fs::path binary = root / "binary";
  Scratch() {
    fs::create_directories(text);
    fs::create_directories(binary);
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(root, ec);
  }
  void reset_text() const {
    write(text / "cameras.txt", "1 PINHOLE 752 480 458.654 457.296 367.215 248.375\n");
    write(text / "images.txt", "1 1 0 0 0 0 0 0 1 1403636579000000000.png\n\n");
  }
  void reset_binary() const {
    write(binary / "cameras.bin", cameras_bin());
    write(binary / "images.bin", images_bin());
  }
};

void check(const bench::TumTrajectory& t) {
  FUZZ_CHECK(!t.poses.empty());
  FUZZ_CHECK(t.lines.size() == t.poses.size());
  for (std::size_t i = 0; i < t.poses.size(); ++i) {
    const Pose& p = t.poses[i].pose;
    FUZZ_CHECK(p.p.allFinite());
    FUZZ_CHECK(p.q.coeffs().allFinite());
    FUZZ_CHECK(std::abs(p.q.norm() - 1.0) < 1e-9);
    FUZZ_CHECK(i == 0 || t.poses[i].t_ns > t.poses[i - 1].t_ns);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const Scratch scratch;
  if (size == 0) return 0;
  const int which = data[0] % 5;
  const std::string_view bytes(reinterpret_cast<const char*>(data + 1), size - 1);
  fs::path read_dir;
  if (which == 0) {
    write(scratch.tum, bytes);
  } else if (which <= 2) {
    scratch.reset_text();
    write(scratch.text / (which == 1 ? "images.txt" : "cameras.txt"), bytes);
    read_dir = scratch.text;
  } else {
    scratch.reset_binary();
    write(scratch.binary / (which == 3 ? "images.bin" : "cameras.bin"), bytes);
    read_dir = scratch.binary;
  }
  try {
    check(which == 0 ? bench::read_tum_checked(scratch.tum) : bench::read_colmap_model(read_dir));
  } catch (const InputError&) {
    // The documented rejection: a message naming the file and the line or record.
  }
  return 0;
}
