#include "geoposed/simulate/simulator.hpp"

#include <chrono>
#include <cmath>
#include <fstream>
#include <numbers>

#include "geoposed/core/error.hpp"

#include "geoposed/core/session_writer.hpp"
#include "geoposed/images/session_images.hpp"
#include "geoposed/simulate/imu_model.hpp"
#include "geoposed/simulate/mag_model.hpp"
#include "geoposed/simulate/rng.hpp"

namespace geoposed::simulate {
namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

Simulator::Simulator(Scenario scenario, SimulateOptions options)
    : scenario_(std::move(scenario)), options_(options) {
  duration_s_ = options_.duration_s ? *options_.duration_s : scenario_.duration_s;
  if (!(duration_s_ > 0)) throw std::invalid_argument("duration must be > 0");
  if (!options_.camera) scenario_.cam0.enabled = false;
  if (!options_.profile.empty()) {
    device_ = draw_device(find_device_profile(options_.profile), options_.seed, duration_s_);
    apply_device(*device_, scenario_);
  }
  scene_ = std::make_unique<Scene>(build_scene(scenario_.scene));
  trajectory_ = build_trajectory(scenario_.trajectory, -1.0, duration_s_ + 3.0, options_.seed);
  enu_ = std::make_unique<EnuFrame>(scenario_.origin);
  // Camera mounting: looking along x_P, turned by yaw (left) and pitch (up).
  Eigen::Matrix3d R_PC0;  // columns: x_C = -y_P, y_C = -z_P, z_C = x_P
  R_PC0 << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  const Eigen::Matrix3d R_PC =
      (Eigen::AngleAxisd(scenario_.cam0.yaw_deg * kDeg, Eigen::Vector3d::UnitZ()) *
       Eigen::AngleAxisd(-scenario_.cam0.pitch_deg * kDeg, Eigen::Vector3d::UnitY()))
          .toRotationMatrix() *
      R_PC0 *
      Eigen::AngleAxisd(scenario_.cam0.roll_deg * kDeg, Eigen::Vector3d::UnitZ())
          .toRotationMatrix();
  const Eigen::Matrix3d R_BC = mount_rotation(scenario_.trajectory.imu_mount).transpose() * R_PC;
  Pose T_B_C;
  T_B_C.q = Eigen::Quaterniond(R_BC).normalized();
  T_B_C.p = scenario_.cam0.p_BC;
  T_C_B_ = T_B_C.inverse();
  const std::uint64_t clock = mix64(options_.seed ^ hash_name("clock"));
  host_start_ns_ = 1'000'000'000'000LL + static_cast<TimestampNs>(clock % 1'000'000'000ULL);
  utc_at_zero_ns_ =
      scenario_.utc_start_ns + static_cast<std::int64_t>((clock >> 32) % 1'000'000'000ULL);
}

Simulator::~Simulator() = default;

TimestampNs Simulator::host_ns(double t_s) const {
  return host_start_ns_ + static_cast<TimestampNs>(std::llround(t_s * 1e9));
}

SessionMetadata Simulator::metadata() const {
  SessionMetadata m;
  m.name = scenario_.name;
  m.origin = scenario_.origin;
  if (scenario_.cam0.enabled) {
    CameraCalibration c = scenario_.cam0.calibration;
    c.T_cam_imu = T_C_B_.isometry();
    m.calibration.cam0 = c;
  }
  m.calibration.imu0 = scenario_.imu0.noise;
  if (scenario_.gnss0.enabled) m.calibration.gnss0 = GnssCalibration{scenario_.gnss0.p_imu_antenna};
  if (scenario_.mag0.enabled)
    m.calibration.mag0 = MagCalibration{scenario_.mag0.declination_deg,
                                        scenario_.mag0.declared_hard_iron_sigma_uT};
  return m;
}

Pose Simulator::T_W_C(double t_s) const {
  const TrajectoryState s = trajectory_.state(t_s);
  Pose T_W_B;
  T_W_B.q = s.q_WB;
  T_W_B.p = s.p_WB;
  return T_W_B * T_C_B_.inverse();
}

const Renderer& Simulator::renderer() {
  if (!renderer_) renderer_ = std::make_unique<Renderer>(*scene_, scenario_.cam0.calibration);
  return *renderer_;
}

cv::Mat Simulator::render_radiance(double t_s) {
  const Renderer& r = renderer();
  const CameraCalibration& c = scenario_.cam0.calibration;
  cv::Mat acc(c.height, c.width, CV_32F, cv::Scalar(0));
  const int n = scenario_.cam0.imager.blur_samples;
  const double exposure = scenario_.cam0.imager.exposure_ms * 1e-3;
  for (int k = 0; k < n; ++k) {
    const double t = n == 1 ? t_s : t_s + exposure * ((k + 0.5) / n - 0.5);
    r.render(T_W_C(t), acc, 1.0f / static_cast<float>(n));
  }
  return acc;
}

SimulationResult Simulator::write(const std::filesystem::path& dir) {
  const auto t_start = std::chrono::steady_clock::now();
  SimulationResult res;
  SessionWriter writer(dir, metadata());
  const Scenario& sc = scenario_;

  // IMU and ground truth.
  {
    ImuModel imu(sc.imu0, options_.seed);
    const TimestampNs period = std::llround(1e9 / sc.imu0.noise.update_rate_hz);
    for (TimestampNs k = 0; k * period <= std::llround(duration_s_ * 1e9); ++k) {
      const TimestampNs t_ns = host_start_ns_ + k * period;
      const TrajectoryState s = trajectory_.state(to_seconds(k * period));
      GroundTruthState truth;
      writer.write(imu.measure(t_ns, s, truth));
      writer.write(truth);
      if (options_.on_progress) options_.on_progress("imu0", to_seconds(k * period));
      ++res.imu_samples;
      ++res.ground_truth;
    }
  }
  // Magnetometer.
  if (sc.mag0.enabled) {
    MagModel mag(sc.mag0, *scene_, options_.seed);
    for (int k = 0;; ++k) {
      const double t = 0.0031 + k / sc.mag0.rate_hz;
      if (t > duration_s_) break;
      writer.write(mag.measure(host_ns(t), trajectory_.state(t), t));
      if (options_.on_progress) options_.on_progress("mag0", t);
      ++res.mag_samples;
    }
  }
  // GNSS and PPS.
  if (sc.gnss0.enabled) {
    GnssModel gnss(sc.gnss0, *scene_, *enu_, sc.mag0.declination_deg, options_.seed);
    const std::int64_t period = std::llround(1e9 / sc.gnss0.rate_hz);
    const std::int64_t end_utc = utc_at_zero_ns_ + std::llround(duration_s_ * 1e9);
    std::vector<NmeaLine> lines;
    for (std::int64_t utc = (utc_at_zero_ns_ / period + 1) * period; utc <= end_utc;
         utc += period) {
      const double t = (utc - utc_at_zero_ns_) * 1e-9;
      const TrajectoryState s = trajectory_.state(t);
      const Eigen::Vector3d p_WA = s.p_WB + s.q_WB * sc.gnss0.p_imu_antenna;
      const Eigen::Vector3d v_WA = s.v_WB + s.q_WB * s.w_B.cross(sc.gnss0.p_imu_antenna);
      res.gnss_epochs.push_back(
          gnss.epoch(t, utc, host_start_ns_ + (utc - utc_at_zero_ns_), p_WA, v_WA, lines));
      if (res.gnss_epochs.back().quality > 0) ++res.gnss_epochs_with_fix;
      if (options_.on_progress) options_.on_progress("gnss0", t);
    }
    // An epoch's sentences may arrive after the next epoch starts at high rates and long
    // latencies; keep the file in receive order (stable: sentence order within ties).
    std::stable_sort(lines.begin(), lines.end(),
                     [](const NmeaLine& a, const NmeaLine& b) { return a.rx_ns < b.rx_ns; });
    for (const NmeaLine& l : lines) {
      writer.write(NmeaSentence{l.rx_ns, l.text});
      ++res.nmea_lines;
      if (l.corrupt) ++res.nmea_corrupt;
    }
    res.nmea = std::move(lines);
    if (sc.pps0.enabled) {
      Rng rng(options_.seed, "pps0");
      const std::int64_t sec = 1'000'000'000;
      std::uint64_t seq = 0;
      for (std::int64_t utc = (utc_at_zero_ns_ / sec + 1) * sec; utc <= end_utc; utc += sec) {
        const TimestampNs t =
            host_start_ns_ + (utc - utc_at_zero_ns_) +
            std::llround((sc.pps0.offset_us + rng.normal(sc.pps0.jitter_us)) * 1e3);
        writer.write(PpsEdge{t, seq++});
        ++res.pps_edges;
      }
    }
  }
  // Camera.
  if (sc.cam0.enabled) {
    const CameraCalibration& c = sc.cam0.calibration;
    Imager imager(sc.cam0.imager, c.width, c.height, options_.seed);
    const TimestampNs shift = std::llround(c.timeshift_cam_imu_s * 1e9);
    for (int k = 0;; ++k) {
      const double t = sc.cam0.start_s + k / c.rate_hz;
      if (t > duration_s_) break;
      const auto t0 = std::chrono::steady_clock::now();
      const cv::Mat radiance = render_radiance(t);
      const cv::Mat image = imager.expose(radiance, t);
      res.render_seconds += seconds_since(t0);
      CameraFrame frame;
      frame.t_ns = host_ns(t) - shift;
      frame.sequence = static_cast<std::uint64_t>(k);
      write_frame(writer, frame, image);
      if (options_.on_progress) options_.on_progress("cam0", t);
      ++res.camera_frames;
    }
  }
  writer.close();
  if (device_) {
    const std::filesystem::path file = dir / "state_groundtruth_estimate0" / "device.json";
    std::filesystem::create_directories(file.parent_path());
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out << device_json(*device_);
    if (!out) throw InputError(file, "write failed");
  }
  res.total_seconds = seconds_since(t_start);
  return res;
}

}  // namespace geoposed::simulate
