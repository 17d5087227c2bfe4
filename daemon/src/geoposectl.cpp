// geoposectl: the client of a running geoposed service (or `geoposed replay --socket`).
//
//   geoposectl [--socket PATH] watch [--json | --geopose] [--count N] [--camera]
//              [--keyframes] [--gnss] [--max-rate HZ]
//   geoposectl [--socket PATH] status [--json]
//   geoposectl [--socket PATH] live
//   geoposectl [--socket PATH] record start [--out DIR] [--json]
//   geoposectl [--socket PATH] record stop [--json]
//
// It speaks protocol geoposed.v1 through the client library (geoposed/client.hpp).

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>

#include "cli/conventions.hpp"
#include "geoposed/client.hpp"
#include "geoposed/proto/convert.hpp"
#include "geoposed/proto/geopose.hpp"

namespace {

using geoposed::Client;
using geoposed::ClientError;
namespace v1 = geoposed::v1;
using nlohmann::ordered_json;

const char* source_name(v1::Source s) {
  switch (s) {
    case v1::SOURCE_FILTER:
      return "filter";
    case v1::SOURCE_KEYFRAME:
      return "keyframe";
    case v1::SOURCE_GNSS:
      return "gnss";
    case v1::SOURCE_SLAM:
      return "slam";
    default:
      return "unknown";
  }
}

const char* quality_name(v1::GnssQuality q) {
  static const char* names[] = {"invalid",   "gps",       "dgps",   "pps",       "rtk-fixed",
                                "rtk-float", "estimated", "manual", "simulation"};
  const int i = static_cast<int>(q);
  return i >= 0 && i < 9 ? names[i] : "unknown";
}

ordered_json pose_json(const v1::Pose& p, std::uint64_t sequence) {
  ordered_json j;
  j["t_ns"] = p.t_ns();
  if (p.has_utc_unix_ns()) j["utc_unix_ns"] = p.utc_unix_ns();
  j["latitude_deg"] = p.position().latitude_deg();
  j["longitude_deg"] = p.position().longitude_deg();
  j["height_m"] = p.position().height_m();
  j["p_W"] = {p.p_w().x(), p.p_w().y(), p.p_w().z()};
  j["q_W"] = {p.q_w_frame().w(), p.q_w_frame().x(), p.q_w_frame().y(), p.q_w_frame().z()};
  j["frame"] = p.frame() == v1::FRAME_CAMERA ? "camera" : "body";
  j["source"] = source_name(p.source());
  if (p.has_v_w()) j["v_W"] = {p.v_w().x(), p.v_w().y(), p.v_w().z()};
  if (p.covariance_size() == 36) {
    ordered_json sigma = ordered_json::array();
    for (int i = 0; i < 6; ++i) sigma.push_back(std::sqrt(std::max(0.0, p.covariance(7 * i))));
    j["sigma"] = sigma;  // sqrt of the covariance diagonal [m, m, m, rad, rad, rad]
  }
  j["initialised"] = p.initialised();
  if (p.has_validity())  // protocol 1.1: which parts are valid (position-only before init)
    j["valid"] = {{"position", p.validity().position()},
                  {"velocity", p.validity().velocity()},
                  {"orientation", p.validity().orientation()}};
  j["gnss_quality"] = quality_name(p.gnss_quality());
  j["sequence"] = sequence;
  return j;
}

ordered_json geopose_json(const v1::Pose& p, const geoposed::Geodetic& origin) {
  const auto g =
      geoposed::proto::to_geopose(origin, geoposed::proto::from_message(p.position()),
                                  Eigen::Quaterniond(p.q_w_frame().w(), p.q_w_frame().x(),
                                                     p.q_w_frame().y(), p.q_w_frame().z()));
  ordered_json j;
  j["position"] = {{"lat", g.position.latitude_deg},
                   {"lon", g.position.longitude_deg},
                   {"h", g.position.height_m}};
  j["quaternion"] = {
      {"x", g.q_L_X.x()}, {"y", g.q_L_X.y()}, {"z", g.q_L_X.z()}, {"w", g.q_L_X.w()}};
  return j;
}

ordered_json recording_json(const v1::RecordingStatus& r) {
  ordered_json j;
  j["active"] = r.active();
  j["directory"] = r.directory();
  ordered_json streams = ordered_json::object();
  for (const auto& x : r.streams())
    streams[x.name()] = {{"rows", x.rows()}, {"offered", x.offered()}, {"dropped", x.dropped()}};
  j["streams"] = streams;
  j["images"] = r.images();
  j["dropped"] = r.dropped();
  j["duration_s"] = r.duration_s();
  if (!r.error().empty()) j["error"] = r.error();
  if (!r.stopped_by().empty()) j["stopped_by"] = r.stopped_by();
  return j;
}

/// "recording into DIR for 12.3 s: imu0 2460 rows (0 dropped), ...".
void print_recording(const v1::RecordingStatus& r) {
  if (r.directory().empty()) {
    std::cout << "recording: none" << (r.error().empty() ? "" : " (" + r.error() + ")") << "\n";
    return;
  }
  std::printf("recording: %s %s, %.1f s, %llu dropped%s%s\n",
              r.active() ? "into" : "stopped:", r.directory().c_str(), r.duration_s(),
              static_cast<unsigned long long>(r.dropped()),
              r.stopped_by().empty() ? "" : (", by " + r.stopped_by()).c_str(),
              r.error().empty() ? "" : (", error: " + r.error()).c_str());
  for (const auto& x : r.streams())
    std::printf("  %-8s %10llu rows  %10llu offered  %6llu dropped\n", x.name().c_str(),
                static_cast<unsigned long long>(x.rows()),
                static_cast<unsigned long long>(x.offered()),
                static_cast<unsigned long long>(x.dropped()));
  if (r.images() > 0)
    std::printf("  images   %10llu\n", static_cast<unsigned long long>(r.images()));
  std::cout << std::flush;
}

ordered_json status_json(const v1::Status& s) {
  ordered_json j;
  if (s.has_recording()) j["recording"] = recording_json(s.recording());
  j["uptime_s"] = s.uptime_s();
  j["state"] = s.state();
  j["filter_initialised"] = s.filter_initialised();
  j["fix_quality"] = quality_name(s.fix_quality());
  j["fix_mode"] = s.fix_mode();
  ordered_json sensors = ordered_json::object();
  for (const auto& x : s.sensors())
    sensors[x.name()] = {{"rate_hz", x.rate_hz()},
                         {"samples", x.samples()},
                         {"dropped", x.dropped()},
                         {"errors", x.errors()}};
  j["sensors"] = sensors;
  j["clients"] = s.clients();
  j["published"] = s.published();
  j["publish_dropped"] = s.publish_dropped();
  j["client_sent"] = s.client_sent();
  j["client_dropped"] = s.client_dropped();
  if (s.has_mag_calibration()) {
    const v1::MagCalibrationStatus& m = s.mag_calibration();
    ordered_json c;
    c["converged"] = m.converged();
    c["hard_iron_uT"] = {m.hard_iron_ut().x(), m.hard_iron_ut().y(), m.hard_iron_ut().z()};
    c["hard_iron_sigma_uT"] = {m.hard_iron_sigma_ut().x(), m.hard_iron_sigma_ut().y(),
                               m.hard_iron_sigma_ut().z()};
    c["observable_axes"] = m.observable_axes();
    c["field_determined"] = m.field_determined();
    c["field_norm_uT"] = m.field_norm_ut();
    c["field_inclination_deg"] = m.field_inclination_deg();
    c["residual_rms_uT"] = m.residual_rms_ut();
    c["samples"] = m.samples();
    c["source"] = m.source();
    c["file"] = m.file();
    if (m.has_loaded_saved_unix_ns()) c["loaded_saved_unix_ns"] = m.loaded_saved_unix_ns();
    if (m.has_saved_unix_ns()) c["saved_unix_ns"] = m.saved_unix_ns();
    if (!m.load_error().empty()) c["load_error"] = m.load_error();
    j["mag_calibration"] = c;
  }
  if (s.has_slam()) {
    const v1::SlamStatus& m = s.slam();
    j["slam"] = {{"state", m.state()},
                 {"frames", m.frames()},
                 {"frames_tracked", m.frames_tracked()},
                 {"frames_dropped", m.frames_dropped()},
                 {"keyframes", m.keyframes()},
                 {"map_points", m.map_points()},
                 {"maps", m.maps()},
                 {"tracking_losses", m.tracking_losses()},
                 {"images_skipped", m.images_skipped()}};
  }
  return j;
}

/// "2026-12-18 10:04:05 UTC, 3.2 h ago" for a UTC time [ns since 1970].
std::string when(std::int64_t unix_ns) {
  const std::time_t t = static_cast<std::time_t>(unix_ns / 1000000000);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S UTC", &tm);
  const double age_s = (std::chrono::duration_cast<std::chrono::nanoseconds>(
                            std::chrono::system_clock::now().time_since_epoch())
                            .count() -
                        unix_ns) *
                       1e-9;
  char age[48];
  if (age_s < 120)
    std::snprintf(age, sizeof age, "%.0f s ago", age_s);
  else if (age_s < 7200)
    std::snprintf(age, sizeof age, "%.0f min ago", age_s / 60);
  else if (age_s < 172800)
    std::snprintf(age, sizeof age, "%.1f h ago", age_s / 3600);
  else
    std::snprintf(age, sizeof age, "%.0f days ago", age_s / 86400);
  return std::string(buf) + ", " + age;
}

void print_mag_calibration(const v1::MagCalibrationStatus& m) {
  std::printf("magnetometer calibration: %s, %s\n", m.converged() ? "converged" : "not converged",
              m.source() == "stored"
                  ? ("loaded from " + m.file()).c_str()
                  : ("learned (" + std::to_string(m.samples()) + " samples this run)").c_str());
  std::printf("  hard iron  [%.2f %.2f %.2f] uT  sigma [%.2f %.2f %.2f] uT\n", m.hard_iron_ut().x(),
              m.hard_iron_ut().y(), m.hard_iron_ut().z(), m.hard_iron_sigma_ut().x(),
              m.hard_iron_sigma_ut().y(), m.hard_iron_sigma_ut().z());
  std::printf("  observable axes %u of 3%s, field %.1f uT at %.1f deg, residual %.2f uT\n",
              m.observable_axes(), m.field_determined() ? "" : " (field not determined)",
              m.field_norm_ut(), m.field_inclination_deg(), m.residual_rms_ut());
  if (m.has_loaded_saved_unix_ns())
    std::printf("  stored one loaded at start: saved %s\n", when(m.loaded_saved_unix_ns()).c_str());
  if (!m.load_error().empty()) std::printf("  stored one ignored: %s\n", m.load_error().c_str());
  if (m.has_saved_unix_ns())
    std::printf("  saved to %s: %s\n", m.file().c_str(), when(m.saved_unix_ns()).c_str());
  else if (m.file().empty())
    std::printf("  not kept across restarts (no state directory, or a replay)\n");
}

struct WatchOptions {
  bool json = false, geopose = false, camera = false, keyframes = false, gnss = false;
  long count = 0;
  double max_rate = 0;
};

int watch(const std::string& socket, const WatchOptions& o) {
  Client c = Client::connect(socket);
  std::optional<geoposed::Geodetic> origin;
  if (c.hello().has_origin()) origin = geoposed::proto::from_message(c.hello().origin());
  std::vector<v1::Stream> streams = {v1::STREAM_POSE};
  if (o.camera) streams = {v1::STREAM_CAMERA_POSE};
  if (o.keyframes) streams.push_back(v1::STREAM_KEYFRAME);
  if (o.gnss) streams.push_back(v1::STREAM_GNSS);
  c.subscribe(streams, o.max_rate);
  long printed = 0;
  while (o.count <= 0 || printed < o.count) {
    auto env = c.next();
    if (!env) {
      std::cerr << "geoposectl: " << socket << ": the server closed the connection\n";
      return o.count > 0 ? 1 : 0;
    }
    if (env->has_origin()) origin = geoposed::proto::from_message(env->origin().origin());
    if (env->has_drop_notice())
      std::cerr << "geoposectl: " << env->drop_notice().dropped()
                << " messages dropped by the server (this client read too slowly)\n";
    const v1::Pose* pose = nullptr;
    ordered_json extra;
    if (env->has_pose()) pose = &env->pose();
    if (env->has_keyframe()) {
      pose = &env->keyframe().pose();
      extra["keyframe_id"] = env->keyframe().keyframe_id();
      extra["revision"] = env->keyframe().revision();
    }
    if (env->has_gnss_fix() && o.json) {
      const auto& f = env->gnss_fix();
      ordered_json j;
      j["t_ns"] = f.t_ns();
      j["latitude_deg"] = f.position().latitude_deg();
      j["longitude_deg"] = f.position().longitude_deg();
      j["height_m"] = f.position().height_m();
      j["source"] = "gnss";
      j["mode"] = f.mode();
      j["quality"] = quality_name(f.quality());
      std::cout << j.dump() << "\n" << std::flush;
    }
    if (!pose) continue;
    if (o.geopose) {
      if (!origin) continue;  // cannot happen: the server sends the origin first
      std::cout << geopose_json(*pose, *origin).dump() << "\n";
    } else if (o.json) {
      ordered_json j = pose_json(*pose, env->sequence());
      for (auto& [k, v] : extra.items()) j[k] = v;
      std::cout << j.dump() << "\n";
    } else {
      if (env->has_keyframe())
        std::printf("keyframe %llu rev %u ",
                    static_cast<unsigned long long>(env->keyframe().keyframe_id()),
                    env->keyframe().revision());
      std::printf("%s %.9f  lat %.8f lon %.8f h %.3f  q [%.5f %.5f %.5f %.5f]\n",
                  source_name(pose->source()), pose->t_ns() * 1e-9, pose->position().latitude_deg(),
                  pose->position().longitude_deg(), pose->position().height_m(),
                  pose->q_w_frame().w(), pose->q_w_frame().x(), pose->q_w_frame().y(),
                  pose->q_w_frame().z());
    }
    std::cout << std::flush;
    ++printed;
  }
  return 0;
}

int status(const std::string& socket, bool json) {
  Client c = Client::connect(socket);
  c.request_status();
  for (;;) {
    auto env = c.next(5000);
    if (!env) {
      std::cerr << "geoposectl: " << socket << ": no status from the server\n";
      return 1;
    }
    if (!env->has_status()) continue;
    const ordered_json j = status_json(env->status());
    if (json) {
      std::cout << j.dump() << "\n";
    } else {
      std::cout << "geoposed " << c.hello().software_version() << " (protocol "
                << c.hello().protocol_major() << "." << c.hello().protocol_minor() << ")\n"
                << "state:    " << env->status().state() << "\n"
                << "uptime:   " << env->status().uptime_s() << " s\n"
                << "filter:   "
                << (env->status().filter_initialised() ? "initialised" : "not initialised") << "\n"
                << "gnss fix: " << quality_name(env->status().fix_quality()) << " (mode "
                << env->status().fix_mode() << ")\n"
                << "clients:  " << env->status().clients() << "\n"
                << "published " << env->status().published() << ", dropped before the server "
                << env->status().publish_dropped() << "\n";
      for (const auto& s : env->status().sensors())
        std::printf("  %-8s %8.1f Hz  %10llu samples  %6llu dropped  %6llu errors\n",
                    s.name().c_str(), s.rate_hz(), static_cast<unsigned long long>(s.samples()),
                    static_cast<unsigned long long>(s.dropped()),
                    static_cast<unsigned long long>(s.errors()));
      std::cout << std::flush;
      if (env->status().has_mag_calibration())
        print_mag_calibration(env->status().mag_calibration());
      if (env->status().has_slam()) {
        const v1::SlamStatus& m = env->status().slam();
        std::printf(
            "slam:     %s, %llu keyframes, %llu map points (%llu maps), %llu of %llu frames "
            "tracked, %llu dropped, %llu tracking losses, %llu images skipped\n",
            m.state().c_str(), static_cast<unsigned long long>(m.keyframes()),
            static_cast<unsigned long long>(m.map_points()),
            static_cast<unsigned long long>(m.maps()),
            static_cast<unsigned long long>(m.frames_tracked()),
            static_cast<unsigned long long>(m.frames()),
            static_cast<unsigned long long>(m.frames_dropped()),
            static_cast<unsigned long long>(m.tracking_losses()),
            static_cast<unsigned long long>(m.images_skipped()));
      }
      if (env->status().has_recording()) print_recording(env->status().recording());
    }
    return 0;
  }
}

/// The first protocol_minor with RecordRequest.
constexpr std::uint32_t kRecordMinor = 2;
/// How long a reply may take: a stop drains the recorder's queue and syncs the disk.
constexpr int kRecordReplyTimeoutMs = 60000;

int record(const std::string& socket, bool start, const std::string& out, bool json) {
  Client c = Client::connect(socket);
  if (c.hello().protocol_minor() < kRecordMinor) {
    std::cerr << "geoposectl: " << socket << ": the service speaks protocol "
              << c.hello().protocol_major() << "." << c.hello().protocol_minor()
              << ", which cannot record (1." << kRecordMinor << " or later needed)\n";
    return 1;
  }
  v1::Envelope e;
  v1::RecordRequest& r = *e.mutable_record_request();
  r.set_action(start ? v1::RecordRequest::ACTION_START : v1::RecordRequest::ACTION_STOP);
  // The server's directory: a relative --out is taken from here (the client's directory).
  if (!out.empty()) r.set_directory(std::filesystem::absolute(out).lexically_normal().string());
  r.set_request_id(1);
  c.send(e);
  const char* what = start ? "record start" : "record stop";
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::milliseconds(kRecordReplyTimeoutMs);
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          deadline - std::chrono::steady_clock::now())
                          .count();
    auto env = left > 0 ? c.next(static_cast<int>(left)) : std::nullopt;
    if (!env) {
      std::cerr << "geoposectl: " << what << ": " << socket
                << (c.closed() ? ": the service closed the connection without a reply\n"
                               : ": no reply from the service\n");
      return 1;
    }
    if (env->has_goodbye()) {
      std::cerr << "geoposectl: " << what << ": " << socket
                << ": the service closed the connection: " << env->goodbye().reason() << "\n";
      return 1;
    }
    if (!env->has_record_reply() || env->record_reply().request_id() != 1) continue;
    const v1::RecordReply& reply = env->record_reply();
    if (json) {
      ordered_json j;
      j["ok"] = reply.ok();
      if (!reply.error().empty()) j["error"] = reply.error();
      if (reply.has_recording()) j["recording"] = recording_json(reply.recording());
      std::cout << j.dump() << "\n" << std::flush;
    } else if (reply.has_recording()) {
      print_recording(reply.recording());
    }
    if (!reply.ok()) {
      std::cerr << "geoposectl: " << what << ": " << reply.error() << "\n";
      return 1;
    }
    return 0;
  }
}

int live(const std::string& socket) {
  Client c = Client::connect(socket);
  c.subscribe({v1::STREAM_POSE, v1::STREAM_GNSS, v1::STREAM_STATUS}, 10.0);
  v1::Pose pose;
  v1::GnssFix fix;
  v1::Status st;
  std::uint64_t poses = 0, dropped = 0;
  auto last_draw = std::chrono::steady_clock::now();
  for (;;) {
    auto env = c.next(1000);
    if (!env && c.closed()) {
      std::cout << "\nserver closed the connection\n";
      return 0;
    }
    if (env) {
      if (env->has_pose()) {
        pose = env->pose();
        ++poses;
      }
      if (env->has_gnss_fix()) fix = env->gnss_fix();
      if (env->has_status()) st = env->status();
      if (env->has_drop_notice()) dropped = env->drop_notice().dropped_total();
    }
    const auto now = std::chrono::steady_clock::now();
    if (now - last_draw < std::chrono::milliseconds(200)) continue;
    last_draw = now;
    const auto& q = pose.q_w_frame();
    const double yaw =
        std::atan2(2 * (q.w() * q.z() + q.x() * q.y()), 1 - 2 * (q.y() * q.y() + q.z() * q.z()));
    std::printf("\033[H\033[2J");
    std::printf("geoposed %s  state: %s  uptime %.0f s\n", c.hello().software_version().c_str(),
                st.state().c_str(), st.uptime_s());
    std::printf("pose      t %.3f s  %s  (%llu received, %llu dropped)\n", pose.t_ns() * 1e-9,
                pose.initialised() ? "initialised" : "NOT initialised",
                static_cast<unsigned long long>(poses), static_cast<unsigned long long>(dropped));
    std::printf("position  lat %.8f  lon %.8f  h %.3f m\n", pose.position().latitude_deg(),
                pose.position().longitude_deg(), pose.position().height_m());
    std::printf("ENU       e %.3f  n %.3f  u %.3f m\n", pose.p_w().x(), pose.p_w().y(),
                pose.p_w().z());
    if (pose.covariance_size() == 36)
      std::printf("sigma     e %.3f  n %.3f  u %.3f m   yaw(ENU) %.2f deg\n",
                  std::sqrt(pose.covariance(0)), std::sqrt(pose.covariance(7)),
                  std::sqrt(pose.covariance(14)), yaw * 180 / std::numbers::pi);
    std::printf("gnss      %s mode %u  hdop %.1f  sats %u\n", quality_name(fix.quality()),
                fix.mode(), fix.hdop(), fix.satellites_used());
    for (const auto& s : st.sensors())
      std::printf("  %-8s %8.1f Hz  dropped %llu  errors %llu\n", s.name().c_str(), s.rate_hz(),
                  static_cast<unsigned long long>(s.dropped()),
                  static_cast<unsigned long long>(s.errors()));
    std::fflush(stdout);
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"geoposectl: client of the geoposed pose service", "geoposectl"};
  app.set_version_flag("--version", std::string("geoposectl ") + GEOPOSED_VERSION);
  app.require_subcommand(1);
  std::string socket = "/run/geoposed/geoposed.sock";
  if (const char* env = std::getenv("GEOPOSED_SOCKET")) socket = env;
  app.add_option("--socket", socket,
                 "the service's socket (default $GEOPOSED_SOCKET or " + socket + ")");

  WatchOptions wo;
  auto* w = app.add_subcommand("watch", "print poses as they arrive");
  auto* json_flag = w->add_flag("--json", wo.json, "one JSON object per pose");
  w->add_flag("--geopose", wo.geopose, "one OGC GeoPose Basic-Quaternion JSON object per pose")
      ->excludes(json_flag);
  w->add_option("--count", wo.count, "exit after N poses (0: never)")
      ->check(geoposed::cli::non_negative_number());
  w->add_flag("--camera", wo.camera, "the camera frame's poses instead of the body's");
  w->add_flag("--keyframes", wo.keyframes, "also keyframe poses (and their revisions)");
  w->add_flag("--gnss", wo.gnss, "also raw GNSS fixes (with --json)");
  w->add_option("--max-rate", wo.max_rate, "at most this many poses per second (0: all)")
      ->check(geoposed::cli::non_negative_number());

  bool status_json_flag = false;
  auto* s = app.add_subcommand("status", "print the service's status once");
  s->add_flag("--json", status_json_flag, "as one JSON object");
  auto* l = app.add_subcommand("live", "a live human-readable view (Ctrl-C to quit)");
  auto* rec = app.add_subcommand("record", "start or stop the service's recording");
  rec->require_subcommand(1);
  std::string record_out;
  bool record_json = false;
  auto* rs = rec->add_subcommand(
      "start", "start recording the service's devices into a session (docs/recording.md)");
  rs->add_option("--out", record_out,
                 "the session directory to create (a relative one is taken from here); "
                 "default: a new one under the configuration's record.directory");
  rs->add_flag("--json", record_json, "the reply as one JSON object");
  auto* rp = rec->add_subcommand("stop", "stop the recording and print its counters");
  rp->add_flag("--json", record_json, "the reply as one JSON object");

  app.footer(
      "Exit status: 0 success; 1 the work failed (no service on the socket, connection\n"
      "lost before --count poses, a record request refused); 2 bad usage (unknown command or\n"
      "option, invalid value).");
  if (const auto status = geoposed::cli::parse(app, argc, argv, std::cout, std::cerr))
    return *status;
  try {
    if (w->parsed()) return watch(socket, wo);
    if (s->parsed()) return status(socket, status_json_flag);
    if (l->parsed()) return live(socket);
    if (rs->parsed()) return record(socket, true, record_out, record_json);
    if (rp->parsed()) return record(socket, false, {}, record_json);
  } catch (const ClientError& e) {
    std::cerr << "geoposectl: " << e.what() << "\n";
    return 1;
  }
  return 2;
}
