#include "session_frames.hpp"

#include <algorithm>
#include <stdexcept>
#include <variant>

#include "geoposed/core/session.hpp"
#include "geoposed/core/session_reader.hpp"
#include "geoposed/images/session_images.hpp"
#include "geoposed/simulate/scenario.hpp"
#include "geoposed/simulate/simulator.hpp"

namespace geoposed::testing {

Pose SessionFrames::T_W_C(TimestampNs t_cam_ns) const {
  if (truth.empty()) throw std::runtime_error("session has no ground truth");
  const TimestampNs t = t_cam_ns + static_cast<TimestampNs>(cam0.timeshift_cam_imu_s * 1e9);
  auto after =
      std::lower_bound(truth.begin(), truth.end(), t,
                       [](const GroundTruthState& s, TimestampNs v) { return s.t_ns < v; });
  Pose T_W_B;
  if (after == truth.begin() || after == truth.end()) {
    const auto& s = after == truth.end() ? truth.back() : truth.front();
    T_W_B = {s.q_WB, s.p_WB};
  } else {
    const auto& b = *after;
    const auto& a = *(after - 1);
    const double u = b.t_ns == a.t_ns ? 0.0 : double(t - a.t_ns) / double(b.t_ns - a.t_ns);
    T_W_B = {a.q_WB.slerp(u, b.q_WB).normalized(), a.p_WB + u * (b.p_WB - a.p_WB)};
  }
  const Pose T_B_C = Pose::from_isometry(cam0.T_cam_imu).inverse();
  return T_W_B * T_B_C;
}

SessionFrames read_session_frames(const std::filesystem::path& dir, std::size_t max_frames) {
  const SessionLayout layout = open_session(dir);
  SessionFrames out;
  if (!layout.metadata.calibration.cam0) throw std::runtime_error(dir.string() + ": no cam0");
  out.cam0 = *layout.metadata.calibration.cam0;
  SessionReader::Options options;
  options.include_ground_truth = false;
  SessionReader reader(layout, options);
  while (auto sample = reader.next()) {
    if (const auto* frame = std::get_if<CameraFrame>(&*sample)) {
      out.t_ns.push_back(frame->t_ns);
      out.images.push_back(load_image(*frame));
      if (out.images.size() >= max_frames) break;
    }
  }
  if (layout.has(StreamId::kGroundTruth)) out.truth = read_ground_truth(layout);
  return out;
}

std::optional<std::filesystem::path> euroc_micro_dir() {
  const std::filesystem::path dir =
      std::filesystem::path(GEOPOSED_SHARED_DATA_DIR) / "euroc-v1_01-micro";
  if (!std::filesystem::exists(dir / "mav0" / "cam0" / "data.csv")) return std::nullopt;
  return dir;
}

void simulate_smoke(const std::filesystem::path& dir, double duration_s, std::uint64_t seed) {
  simulate::SimulateOptions options;
  options.seed = seed;
  options.duration_s = duration_s;
  simulate::Simulator simulator(simulate::find_scenario("smoke"), options);
  simulator.write(dir);
}

}  // namespace geoposed::testing
