// `geoposed session info DIR`: reads a whole session and prints what was read as one
// JSON object (../shared/spec/cli.md). Exit status 0 when the session is usable.

#include <fmt/format.h>

#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "geoposed/core/error.hpp"
#include "geoposed/core/session_reader.hpp"

namespace geoposed::commands {
namespace {

using nlohmann::ordered_json;

ordered_json calibration_json(const SessionCalibration& c) {
  ordered_json j = ordered_json::object();
  if (c.cam0) {
    const CameraCalibration& k = *c.cam0;
    ordered_json T = ordered_json::array();
    const Eigen::Matrix4d M = k.T_cam_imu.matrix();
    for (int r = 0; r < 4; ++r) T.push_back({M(r, 0), M(r, 1), M(r, 2), M(r, 3)});
    j["cam0"] = {{"camera_model", k.camera_model},
                 {"intrinsics", {k.fu, k.fv, k.pu, k.pv}},
                 {"distortion_model", to_string(k.distortion_model)},
                 {"distortion_coeffs", k.distortion_coeffs},
                 {"resolution", {k.width, k.height}},
                 {"T_cam_imu", T},
                 {"timeshift_cam_imu", k.timeshift_cam_imu_s},
                 {"rate_hz", k.rate_hz}};
  }
  if (c.imu0) {
    const ImuNoiseModel& n = *c.imu0;
    j["imu0"] = {{"update_rate", n.update_rate_hz},
                 {"gyroscope_noise_density", n.gyroscope_noise_density},
                 {"gyroscope_random_walk", n.gyroscope_random_walk},
                 {"accelerometer_noise_density", n.accelerometer_noise_density},
                 {"accelerometer_random_walk", n.accelerometer_random_walk}};
  }
  if (c.gnss0) {
    const Eigen::Vector3d& p = c.gnss0->p_imu_antenna;
    j["gnss0"] = {{"p_imu_antenna", {p.x(), p.y(), p.z()}}};
  }
  if (c.mag0) {
    j["mag0"] = ordered_json::object();
    if (c.mag0->declination_deg) j["mag0"]["declination_deg"] = *c.mag0->declination_deg;
  }
  return j;
}

int run_session_info(const std::string& dir) {
  try {
    SessionReader reader(open_session(dir));
    while (reader.next()) {
    }
    const SessionLayout& layout = reader.layout();
    ordered_json out;
    out["path"] = layout.root.string();
    out["format"] = layout.plain_euroc ? "euroc" : "geoposed-session";
    if (!layout.metadata.name.empty()) out["name"] = layout.metadata.name;
    if (layout.metadata.origin) {
      const Geodetic& o = *layout.metadata.origin;
      out["origin"] = {{"latitude_deg", o.latitude_deg},
                       {"longitude_deg", o.longitude_deg},
                       {"height_m", o.height_m}};
    } else {
      out["origin"] = nullptr;
    }
    ordered_json streams = ordered_json::object();
    for (StreamId id : layout.streams) {
      const StreamStats& st = reader.stats(id);
      ordered_json s;
      s["file"] = layout.data_file(id).string();
      s["samples"] = st.samples;
      s["skipped"] = st.skipped;
      s["skipped_by_reason"] = st.skipped_by_reason;
      if (st.samples > 0) {
        s["first_ns"] = st.first_ns;
        s["last_ns"] = st.last_ns;
        s["duration_s"] = to_seconds(st.last_ns - st.first_ns);
      } else {
        s["first_ns"] = nullptr;
        s["last_ns"] = nullptr;
      }
      s["mean_rate_hz"] = st.mean_rate_hz();
      streams[folder_name(id)] = s;
    }
    out["streams"] = streams;
    out["calibration"] = calibration_json(layout.metadata.calibration);
    ordered_json skipped = ordered_json::array();
    for (const SkippedRow& r : reader.skipped_rows())
      skipped.push_back({{"file", r.file.string()},
                         {"line", r.line},
                         {"reason", r.reason},
                         {"detail", r.detail}});
    out["skipped_rows"] = skipped;
    out["notes"] = layout.notes;
    std::cout << out.dump(2) << '\n';
    for (const SkippedRow& r : reader.skipped_rows())
      std::cerr << fmt::format("{}:{}: skipped: {} ({})\n", r.file.string(), r.line, r.reason,
                               r.detail);
    if (layout.streams.empty()) {
      std::cerr << "geoposed session info: " << dir << ": no streams present\n";
      return 1;
    }
    return 0;
  } catch (const InputError& e) {
    std::cerr << "geoposed session info: " << e.what() << '\n';
    return 1;
  }
}

}  // namespace

void register_session(CLI::App& app, int& exit_code) {
  CLI::App* session = app.add_subcommand("session", "Inspect recorded sessions");
  session->require_subcommand(1);
  CLI::App* info = session->add_subcommand(
      "info", "Read a session and print what was read (streams, counts, calibration) as JSON");
  auto dir = std::make_shared<std::string>();
  info->add_option("DIR", *dir, "Session directory (geoposed session or EuRoC MAV folder)")
      ->required();
  info->callback([dir, &exit_code] { exit_code = run_session_info(*dir); });
}

}  // namespace geoposed::commands
