// Issue 6's "done when", with the real daemon: `geoposed replay` on a simulated session,
// serving its socket exactly as the service does.
//
// 1. Started through systemd-socket-activate (the listening socket passed as LISTEN_FDS;
//    the first connection starts it) with NOTIFY_SOCKET pointing at the test: READY,
//    STATUS, WATCHDOG and STOPPING arrive; 16 clients connected before the stream
//    starts (--wait-clients) receive all of it in order (sequence numbers without gaps,
//    pose times strictly increasing); a stalled client loses only its own messages and
//    is told so when it reads; a client sending garbage is disconnected; the poses equal
//    filter.tum of the same replay.
// 2. gpsd's own clients against `replay --gpsd`: `gpspipe -w` prints TPV and ATT that
//    are the fused poses of filter.tum (ENU at the summary.json origin -> WGS84;
//    heading/pitch/roll of body x/y/z, docs/conventions.md); `gpspipe -r` prints
//    GGA/RMC at those positions.
//
// No timing assertions: every wait is on a condition, with generous timeouts.

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <limits>
#include <map>
#include <numbers>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "activated_connect.hpp"
#include "child.hpp"
#include "geoposed/client.hpp"
#include "geoposed/core/geodesy.hpp"
#include "geoposed/core/session.hpp"
#include "geoposed/core/tum.hpp"
#include "notify_listener.hpp"
#include "run.hpp"
#include "temp_dir.hpp"

namespace geoposed {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

constexpr int kClients = 16;
constexpr const char* kDuration = "12";  // session seconds
constexpr double kDeg = 180.0 / std::numbers::pi;  // degrees per radian

int connect_unix(const std::filesystem::path& path) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::strncpy(a.sun_path, path.c_str(), sizeof a.sun_path - 1);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

bool send_all(int fd, const std::string& bytes) {
  return ::send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(bytes.size());
}

/// Rows of a TUM file by time (a time can appear twice: an IMU-time pose and the pose
/// at a GNSS fix of the same instant).
std::multimap<TimestampNs, Pose> by_time(const std::vector<StampedPose>& rows) {
  std::multimap<TimestampNs, Pose> m;
  for (const auto& r : rows) m.emplace(r.t_ns, r.pose);
  return m;
}

/// Equal to the printed precision of a TUM row (9 decimals), either sign of q.
bool equals_row(const v1::Pose& p, const Pose& row) {
  constexpr double tol = 1.01e-9;
  const Eigen::Vector3d pw(p.p_w().x(), p.p_w().y(), p.p_w().z());
  Eigen::Vector4d q(p.q_w_frame().w(), p.q_w_frame().x(), p.q_w_frame().y(), p.q_w_frame().z());
  const Eigen::Vector4d r(row.q.w(), row.q.x(), row.q.y(), row.q.z());
  if (q.dot(r) < 0) q = -q;
  return (pw - row.p).cwiseAbs().maxCoeff() <= tol && (q - r).cwiseAbs().maxCoeff() <= tol;
}

/// Waits until `pred` holds or `timeout_ms` passed; returns pred().
template <typename Pred>
bool wait_until(Pred pred, int timeout_ms) {
  const auto end = Clock::now() + std::chrono::milliseconds(timeout_ms);
  while (!pred()) {
    if (Clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

/// The time stamps of a session's imu0/data.csv.
std::set<TimestampNs> imu_times(const std::filesystem::path& session) {
  std::set<TimestampNs> t;
  std::istringstream in(testing::read_file(session / "imu0" / "data.csv"));
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line[0] != '#') t.insert(std::stoll(line.substr(0, line.find(','))));
  return t;
}

class ReplayService : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir;
    const auto r = testing::run({GEOPOSED_BINARY, "simulate", "--out", session(), "--scenario",
                                 "smoke", "--no-camera", "--seed", "5", "--duration", kDuration});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string session() { return (*dir_ / "session").string(); }
  static std::set<TimestampNs> session_imu_times() { return imu_times(*dir_ / "session"); }
  static testing::TempDir* dir_;
};
testing::TempDir* ReplayService::dir_ = nullptr;

struct Received {
  std::vector<v1::Envelope> all;  // every published (sequence > 0) envelope
  std::vector<v1::Pose> poses;    // full body poses (filter.tum rows)
  std::vector<v1::Pose> position_only;  // before initialisation (filter_position.csv rows)
  std::uint64_t dropped = 0;
  std::string error;
};

/// One reader thread per client, each collecting what it receives until it has a body
/// pose at or after the last pose time (known once the replay has finished: set it with
/// finish()), its connection closes, or it gives up.
class StreamReaders {
 public:
  explicit StreamReaders(std::vector<Client>& clients) : got_(clients.size()) {
    for (std::size_t i = 0; i < clients.size(); ++i)
      threads_.emplace_back([this, &c = clients[i], &g = got_[i]] { read(c, g); });
  }
  ~StreamReaders() {
    give_up_ = true;
    for (auto& t : threads_)
      if (t.joinable()) t.join();
  }

  /// The replay has finished and its last pose is at `last_t` (nullopt: it failed; the
  /// readers give up). Waits for every reader; one that has not got the last pose after
  /// `timeout_ms` gives up. Returns what each received.
  std::vector<Received>& finish(std::optional<TimestampNs> last_t, int timeout_ms) {
    if (last_t) last_t_ = *last_t;
    else give_up_ = true;
    std::thread watchdog([this, timeout_ms] {
      for (int k = 0; k < timeout_ms / 100 && !give_up_; ++k)
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      give_up_ = true;
    });
    for (auto& t : threads_) t.join();
    give_up_ = true;
    watchdog.join();
    return got_;
  }

 private:
  void read(Client& c, Received& g) {
    try {
      while (!give_up_) {
        if (!g.poses.empty() && g.poses.back().t_ns() >= last_t_) break;
        auto e = c.next(200);
        if (!e) {
          if (c.closed()) break;
          continue;
        }
        if (e->sequence() > 0) g.all.push_back(*e);
        if (e->has_drop_notice()) g.dropped += e->drop_notice().dropped();
        if (e->has_pose() && e->pose().frame() == v1::FRAME_BODY) {
          const v1::Pose& p = e->pose();
          const bool full = !p.has_validity() || p.validity().orientation();
          (full ? g.poses : g.position_only).push_back(p);
        }
      }
    } catch (const std::exception& ex) {
      g.error = ex.what();
    }
  }

  std::vector<Received> got_;
  std::atomic<TimestampNs> last_t_{std::numeric_limits<TimestampNs>::max()};
  std::atomic<bool> give_up_{false};
  std::vector<std::thread> threads_;
};

// Issue 16: at --speed max the pipeline outran the publisher's loop, which dropped the
// oldest items of its hand-over queue without a trace (58,746 of 122,812 poses, with
// consecutive sequence numbers). Replay now waits for room instead. With a client queue
// that holds the whole session (so no client can lose its own frames), each of 16 clients
// must get every pose of filter.tum at an IMU sample, and every published message with
// no gap in the sequence numbers. (This end-to-end check passes with the old publisher
// too on this machine: its loop kept up with these in-process readers. The loss needs a
// loop slower than the pipeline, which Publisher.BlockWhenFullLosesNothingFromAFastProducer
// forces; this test holds the contract for the whole replay.)
TEST_F(ReplayService, AtMaxSpeedSixteenClientsGetEveryMessage) {
  testing::TempDir dir;
  const auto long_session = dir / "session";
  const auto sim = testing::run({GEOPOSED_BINARY, "simulate", "--out", long_session.string(),
                                 "--scenario", "smoke", "--no-camera", "--seed", "6",
                                 "--duration", "120"});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  testing::write_file(dir / "geoposed.yaml", "service:\n  client_queue: 65536\n");
  const auto sock = dir / "geoposed.sock";
  const auto out = dir / "out";
  testing::Child server({GEOPOSED_BINARY, "replay", long_session.string(), "--no-slam",
                         "--imu-poses", "--out", out.string(), "--socket", sock.string(),
                         "--config", (dir / "geoposed.yaml").string(), "--speed", "max",
                         "--wait-clients", std::to_string(kClients), "--linger", "120"});
  ASSERT_TRUE(wait_until([&] { return std::filesystem::exists(sock); }, 20000)) << server.err();
  std::vector<Client> clients;
  for (int i = 0; i < kClients; ++i) clients.push_back(Client::connect(sock.string(), 20000));
  for (auto& c : clients)
    c.subscribe({v1::STREAM_POSE, v1::STREAM_CAMERA_POSE, v1::STREAM_GNSS, v1::STREAM_KEYFRAME,
                 v1::STREAM_CALIBRATION});

  // summary.json is written once every result row is (before --linger): the last pose's
  // time is then known, and each reader stops when it has it.
  StreamReaders readers(clients);
  const bool finished =
      wait_until([&] { return std::filesystem::exists(out / "summary.json"); }, 120000);
  std::set<TimestampNs> imu_pose_times;
  if (finished) {
    const std::set<TimestampNs> imu = imu_times(long_session);
    for (const auto& r : read_tum(out / "filter.tum"))
      if (imu.count(r.t_ns)) imu_pose_times.insert(r.t_ns);
  }
  const std::vector<Received>& got = readers.finish(
      imu_pose_times.empty() ? std::nullopt : std::optional(*imu_pose_times.rbegin()), 60000);
  clients.clear();  // the replay's --linger ends when every client has gone
  ASSERT_TRUE(finished) << server.err();
  ASSERT_GT(imu_pose_times.size(), 20000u);  // more than the hand-over queue holds (8192)

  for (int i = 0; i < kClients; ++i) {
    SCOPED_TRACE("client " + std::to_string(i));
    const Received& g = got[i];
    EXPECT_EQ(g.error, "");
    EXPECT_EQ(g.dropped, 0u);
    std::set<TimestampNs> times;
    for (const auto& p : g.poses) times.insert(p.t_ns());
    EXPECT_EQ(times.size(), imu_pose_times.size());
    EXPECT_TRUE(times == imu_pose_times) << "poses missing from the stream";
    for (std::size_t k = 0; k < g.all.size(); ++k)
      if (g.all[k].sequence() != k + 1) {
        ADD_FAILURE() << "sequence " << g.all[k].sequence() << " at position " << k + 1;
        break;
      }
  }
  EXPECT_EQ(server.wait_exit(60000), 0) << server.err();
}

TEST_F(ReplayService, SocketActivatedReplayServesSixteenClientsTheWholeStream) {
  testing::TempDir dir;
  const auto sock = dir / "geoposed.sock";
  const auto out = dir / "out";
  testing::NotifyListener notify(dir / "notify.sock");
  ASSERT_TRUE(notify.ok());

  // 16 readers + the stalled client subscribe; the garbage client never does.
  testing::Child server({"/usr/bin/systemd-socket-activate",
                         "-l",
                         sock.string(),
                         "--fdname=geoposed",
                         "-E",
                         "NOTIFY_SOCKET=" + (dir / "notify.sock").string(),
                         GEOPOSED_BINARY,
                         "replay",
                         session(),
                         "--no-slam",
                         "--imu-poses",
                         "--out",
                         out.string(),
                         "--socket",
                         sock.string(),
                         "--speed",
                         "2",
                         "--wait-clients",
                         std::to_string(kClients + 1),
                         "--linger",
                         "60"});
  ASSERT_TRUE(wait_until([&] { return std::filesystem::exists(sock); }, 10000)) << server.err();

  // The first connection makes systemd-socket-activate exec the daemon.
  std::vector<Client> clients;
  clients.push_back(testing::connect_when_listening(sock.string(), 20000));
  for (int i = 1; i < kClients; ++i) clients.push_back(Client::connect(sock.string(), 20000));
  EXPECT_EQ(clients[0].hello().protocol_major(), 1u);
  for (auto& c : clients)
    c.subscribe({v1::STREAM_POSE, v1::STREAM_CAMERA_POSE, v1::STREAM_GNSS, v1::STREAM_KEYFRAME,
                 v1::STREAM_CALIBRATION});

  // Garbage: an HTTP request is not a frame (its "length" is far too big).
  const int garbage = connect_unix(sock);
  ASSERT_GE(garbage, 0);
  ASSERT_TRUE(send_all(garbage, "GET / HTTP/1.1\r\nHost: x\r\n\r\n"));

  // Stalled: subscribes, then reads nothing until the stream is over.
  const int stalled = connect_unix(sock);
  ASSERT_GE(stalled, 0);
  {
    v1::Envelope sub;
    sub.mutable_subscribe()->add_streams(v1::STREAM_POSE);
    ASSERT_TRUE(send_all(stalled, proto::encode_frame(sub)));
  }

  // Readers run until they have the last pose of the replay; its time is known once the
  // replay has finished (filter.tum is written before the "replay finished" status).
  StreamReaders readers(clients);
  const bool finished = wait_until([&] { return notify.seen("STATUS=replay finished"); }, 90000);
  std::vector<StampedPose> filter;
  if (finished) filter = read_tum(out / "filter.tum");
  const std::vector<Received>& got = readers.finish(
      filter.empty() ? std::nullopt : std::optional(filter.back().t_ns), 30000);
  ASSERT_TRUE(finished) << server.err();
  ASSERT_GT(filter.size(), 1000u);

  // What each of the 16 must have received: every filter.tum pose at an IMU sample's
  // time. The other rows are the re-estimates at GNSS fix times: they come out after
  // poses of later IMU samples and are kept off the live stream (see
  // daemon/src/publishing_sink.hpp).
  const auto rows = by_time(filter);
  const std::set<TimestampNs> imu_times = session_imu_times();
  std::set<TimestampNs> imu_pose_times;
  for (const auto& r : filter)
    if (imu_times.count(r.t_ns)) imu_pose_times.insert(r.t_ns);
  ASSERT_GT(imu_pose_times.size(), 1000u);

  for (int i = 0; i < kClients; ++i) {
    SCOPED_TRACE("client " + std::to_string(i));
    const Received& g = got[i];
    EXPECT_EQ(g.error, "");
    EXPECT_EQ(g.dropped, 0u);
    // The whole stream, in order: publication numbers 1, 2, 3, ... without a gap.
    ASSERT_FALSE(g.all.empty());
    EXPECT_EQ(g.all.front().sequence(), 1u);
    for (std::size_t k = 1; k < g.all.size(); ++k)
      ASSERT_EQ(g.all[k].sequence(), g.all[k - 1].sequence() + 1) << "message " << k;
    // Poses: strictly increasing times, each one a filter.tum row.
    ASSERT_FALSE(g.poses.empty());
    EXPECT_EQ(g.poses.back().t_ns(), filter.back().t_ns);
    std::set<TimestampNs> seen;
    for (std::size_t k = 0; k < g.poses.size(); ++k) {
      const v1::Pose& p = g.poses[k];
      if (k > 0) {
        ASSERT_GT(p.t_ns(), g.poses[k - 1].t_ns()) << "pose " << k;
      }
      const auto [lo, hi] = rows.equal_range(p.t_ns());
      ASSERT_NE(lo, hi) << "pose " << k << " at t " << p.t_ns() << " is not in filter.tum";
      bool equal = false;
      for (auto it = lo; it != hi; ++it) equal |= equals_row(p, it->second);
      EXPECT_TRUE(equal) << "pose " << k << " at t " << p.t_ns() << " differs from filter.tum";
      seen.insert(p.t_ns());
    }
    // ... and none missing.
    for (TimestampNs t : imu_pose_times) ASSERT_TRUE(seen.count(t)) << "missing pose at " << t;
    // Position-only poses (from the first fix, before the filter is initialised) come
    // before every full one, with their position valid and orientation not.
    for (const v1::Pose& p : g.position_only) {
      EXPECT_LT(p.t_ns(), g.poses.front().t_ns());
      EXPECT_TRUE(p.validity().position());
      EXPECT_FALSE(p.initialised());
    }
  }

  // The stalled client reads now: it lost its oldest frames, is told how many, and then
  // gets the newest ones, in order, up to the last pose.
  {
    proto::FrameDecoder dec;
    std::vector<TimestampNs> t;
    std::uint64_t dropped_total = 0, notices = 0;
    timeval tv{10, 0};
    setsockopt(stalled, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    char buf[65536];
    while (t.empty() || t.back() != filter.back().t_ns) {
      const ssize_t n = recv(stalled, buf, sizeof buf, 0);
      if (n <= 0) break;
      dec.feed(buf, static_cast<std::size_t>(n));
      v1::Envelope e;
      while (dec.next(e) == proto::FrameDecoder::Result::kFrame) {
        if (e.has_pose()) t.push_back(e.pose().t_ns());
        if (e.has_drop_notice()) {
          ++notices;
          dropped_total = e.drop_notice().dropped_total();
        }
      }
    }
    ::close(stalled);
    SCOPED_TRACE(server.err());
    EXPECT_GE(notices, 1u);
    EXPECT_GT(dropped_total, 0u);
    ASSERT_FALSE(t.empty());
    EXPECT_EQ(t.back(), filter.back().t_ns);
    EXPECT_TRUE(std::is_sorted(t.begin(), t.end()));
    EXPECT_LT(t.size(), imu_pose_times.size());
    // every pose it did not get was counted as dropped (the origin frame may be too)
    EXPECT_GE(t.size() + dropped_total, imu_pose_times.size());
  }

  // The garbage client was disconnected (EOF after the hello), with a logged reason.
  {
    timeval tv{10, 0};
    setsockopt(garbage, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    char buf[4096];
    ssize_t n;
    while ((n = recv(garbage, buf, sizeof buf, 0)) > 0) {
    }
    EXPECT_EQ(n, 0) << "the garbage client is still connected";
    ::close(garbage);
  }

  // Everyone gone: the lingering replay stops by itself, cleanly.
  clients.clear();
  EXPECT_EQ(server.wait_exit(30000), 0) << server.err();
  EXPECT_NE(server.err().find("protocol error"), std::string::npos) << server.err();
  EXPECT_TRUE(notify.seen("READY=1"));
  EXPECT_TRUE(notify.seen("WATCHDOG=1"));
  EXPECT_TRUE(notify.seen("STATUS=replaying"));
  EXPECT_TRUE(notify.seen("STOPPING=1"));
}

TEST_F(ReplayService, SigtermStopsCleanlyWritingResultsAndRemovingTheSocket) {
  testing::TempDir dir;
  const auto sock = dir / "run" / "g.sock";
  testing::NotifyListener notify(dir / "notify.sock");
  ASSERT_TRUE(notify.ok());
  // At 1/50 of real time the 12 s session would take 10 minutes, twice the test's 300 s
  // timeout: it cannot end before the signal, however loaded the machine.
  testing::Child server({GEOPOSED_BINARY, "replay", session(), "--no-slam", "--imu-poses", "--out",
                         (dir / "out").string(), "--socket", sock.string(), "--speed", "0.02"},
                        {"NOTIFY_SOCKET=" + (dir / "notify.sock").string()});
  ASSERT_TRUE(wait_until([&] { return notify.seen("STATUS=replaying"); }, 20000)) << server.err();
  EXPECT_TRUE(std::filesystem::exists(sock));
  Client c = Client::connect(sock.string(), 20000);
  c.subscribe({v1::STREAM_POSE});
  EXPECT_EQ(server.stop(SIGTERM, 20000), 0) << server.err();
  EXPECT_NE(server.err().find("stopped by a signal"), std::string::npos) << server.err();
  EXPECT_TRUE(notify.seen("STOPPING=1"));
  EXPECT_FALSE(std::filesystem::exists(std::filesystem::symlink_status(sock)));
  // The results cover what was read: a summary and a filter.tum shorter than the session.
  const json summary = json::parse(testing::read_file(dir / "out" / "summary.json"));
  const std::set<TimestampNs> imu = session_imu_times();
  const double session_s = to_seconds(*imu.rbegin() - *imu.begin());
  EXPECT_LT(summary["session_duration_s"].get<double>(), 0.5 * session_s);
  EXPECT_TRUE(std::filesystem::exists(dir / "out" / "filter.tum"));
  // The client was closed, not left hanging.
  while (c.next(10000)) {
  }
  EXPECT_TRUE(c.closed());
}

// ---------------------------------------------------------------- gpsd clients

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) {
    if (!l.empty() && l.back() == '\r') l.pop_back();
    if (!l.empty()) out.push_back(l);
  }
  return out;
}

/// A filter.tum row as gpsd clients see it.
struct Expected {
  TimestampNs t_ns;
  Geodetic g;
  double heading_deg, pitch_deg, roll_deg;
};

class ReplayGpsd : public ReplayService {
 protected:
  /// Runs the replay serving gpsd on a free loopback port, and `client` against it once
  /// the endpoint is up; returns the client's output.
  testing::RunResult serve_and_run(std::vector<std::string> client) {
    testing::Child server({GEOPOSED_BINARY, "replay", session(), "--no-slam", "--imu-poses",
                           "--out", (work_ / "out").string(), "--gpsd", "127.0.0.1:0", "--speed",
                           "4", "--wait-clients", "1", "--linger", "60"});
    const std::string tag = "gpsd endpoint on ";
    std::string addr;
    wait_until(
        [&] {
          const std::string& e = server.err();
          const auto at = e.find(tag);
          if (at == std::string::npos) return false;
          const auto nl = e.find('\n', at);
          if (nl == std::string::npos) return false;
          addr = e.substr(at + tag.size(), nl - at - tag.size());
          return true;
        },
        20000);
    EXPECT_FALSE(addr.empty()) << server.err();
    if (addr.empty()) return {};
    client.push_back(addr);
    testing::RunResult r = testing::run(client);
    EXPECT_EQ(server.wait_exit(60000), 0) << server.err();
    load_expected();
    return r;
  }

  void load_expected() {
    const json summary = json::parse(testing::read_file(work_ / "out" / "summary.json"));
    const Geodetic origin{summary["origin"]["latitude_deg"].get<double>(),
                          summary["origin"]["longitude_deg"].get<double>(),
                          summary["origin"]["height_m"].get<double>()};
    const EnuFrame W(origin);
    Eigen::Matrix3d R_B_D = Eigen::Matrix3d::Identity();
    if (const auto& cam = open_session(session()).metadata.calibration.cam0) {
      Eigen::Matrix3d R_C_D;
      R_C_D << 0, -1, 0,  //
          0, 0, -1,       //
          1, 0, 0;        // columns: x_D = z_C, y_D = -x_C, z_D = -y_C
      R_B_D = cam->T_cam_imu.linear().transpose() * R_C_D;
    }
    expected_.clear();
    // Before initialisation the endpoint reports the position-only estimates (TPV without
    // ATT): filter_position.csv's rows, all before filter.tum's first.
    {
      std::istringstream rows(testing::read_file(work_ / "out" / "filter_position.csv"));
      for (std::string line; std::getline(rows, line);) {
        if (line.empty() || line[0] == '#') continue;
        std::vector<std::string> f;
        std::stringstream ss(line);
        for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
        if (f.size() < 4) continue;
        const double nan = std::numeric_limits<double>::quiet_NaN();
        expected_.push_back({std::stoll(f[0]),
                             W.to_geodetic(Eigen::Vector3d(std::stod(f[1]), std::stod(f[2]),
                                                           std::stod(f[3]))),
                             nan, nan, nan});
      }
    }
    for (const StampedPose& r : read_tum(work_ / "out" / "filter.tum")) {
      Expected e;
      e.t_ns = r.t_ns;
      e.g = W.to_geodetic(r.pose.p);
      // ATT is the attitude of the device frame D fixed to the camera (docs/gnss.md: x the
      // optical axis, y the image's left, z the image's top), or of the body B without a
      // camera calibration: R_L_D = R_W_L^T R_W_B R_B_C R_C_D in the ENU frame L at the pose.
      const Eigen::Matrix3d R_L_D =
          W.R_W_L(e.g).transpose() * r.pose.q.toRotationMatrix() * R_B_D;
      const Eigen::Vector3d x = R_L_D.col(0), y = R_L_D.col(1), z = R_L_D.col(2);
      e.heading_deg = std::atan2(x.x(), x.y()) * kDeg;  // clockwise from north
      if (e.heading_deg < 0) e.heading_deg += 360;
      e.pitch_deg = std::asin(x.z()) * kDeg;         // nose up
      e.roll_deg = std::atan2(y.z(), z.z()) * kDeg;  // right side down
      expected_.push_back(e);
    }
  }

  /// The filter.tum row at this WGS84 position (to 1e-9 degrees, 0.1 mm; consecutive
  /// 200 Hz rows are millimetres apart), or null.
  /// The filter.tum rows a TPV may report: those after `after` (the endpoint reports in
  /// time order) within the printed precision (1e-9 degrees, 1e-4 m) of its position. A
  /// device standing still has several; a moving one, one.
  std::vector<const Expected*> rows_at(double lat, double lon, double alt,
                                       TimestampNs after) const {
    std::vector<const Expected*> rows;
    for (const Expected& e : expected_)
      if (e.t_ns > after && std::abs(e.g.latitude_deg - lat) <= 1e-9 &&
          std::abs(e.g.longitude_deg - lon) <= 1e-9 && std::abs(e.g.height_m - alt) <= 1e-4)
        rows.push_back(&e);
    return rows;
  }

  testing::TempDir work_;
  std::vector<Expected> expected_;
};

TEST_F(ReplayGpsd, GpspipeJsonPrintsTpvAndAttOfTheFusedPoses) {
  const auto r = serve_and_run({"/usr/bin/gpspipe", "-w", "-n", "60"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_FALSE(expected_.empty());
  int tpv = 0, att = 0;
  bool version = false;
  std::map<std::string, std::vector<const Expected*>> tpv_by_time;  // TPV and ATT of one state share it
  TimestampNs previous_t = std::numeric_limits<TimestampNs>::min();
  for (const auto& line : lines_of(r.out)) {
    const json j = json::parse(line);
    const std::string cls = j["class"];
    if (cls == "VERSION") version = true;
    if (cls == "TPV") {
      SCOPED_TRACE(line);
      ++tpv;
      ASSERT_TRUE(j.contains("lat") && j.contains("lon") && j.contains("altHAE"));
      EXPECT_EQ(j["mode"], 3);
      const auto rows = rows_at(j["lat"].get<double>(), j["lon"].get<double>(),
                                j["altHAE"].get<double>(), previous_t);
      ASSERT_FALSE(rows.empty()) << "no fused pose at this position in filter.tum";
      previous_t = rows.front()->t_ns;
      ASSERT_TRUE(j.contains("time"));
      tpv_by_time[j["time"]] = rows;
    }
    if (cls == "ATT") {
      SCOPED_TRACE(line);
      ++att;
      ASSERT_TRUE(j.contains("time"));
      ASSERT_EQ(tpv_by_time.count(j["time"]), 1u) << "ATT without the TPV of its state";
      // One of the rows at the TPV's position has this attitude (printed to 1e-4 degrees).
      const auto matches = [&](const Expected* e) {
        double dh = j["heading"].get<double>() - e->heading_deg;
        dh -= 360.0 * std::round(dh / 360.0);
        return std::abs(dh) <= 2e-4 && std::abs(j["pitch"].get<double>() - e->pitch_deg) <= 2e-4 &&
               std::abs(j["roll"].get<double>() - e->roll_deg) <= 2e-4;
      };
      const auto& rows = tpv_by_time[j["time"]];
      EXPECT_TRUE(std::any_of(rows.begin(), rows.end(), matches))
          << "no fused pose at the TPV's position has this attitude (" << rows.size()
          << " candidate rows; first: heading " << rows.front()->heading_deg << ", pitch "
          << rows.front()->pitch_deg << ", roll " << rows.front()->roll_deg << ")";
    }
  }
  EXPECT_TRUE(version);
  EXPECT_GE(tpv, 10);
  EXPECT_GE(att, 10);
}

TEST_F(ReplayGpsd, GpspipeRawPrintsGgaAndRmcAtTheFusedPositions) {
  const auto r = serve_and_run({"/usr/bin/gpspipe", "-r", "-n", "40"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_FALSE(expected_.empty());
  std::map<std::string, int> seen;
  for (const auto& line : lines_of(r.out)) {
    if (line[0] != '$') continue;
    SCOPED_TRACE(line);
    const auto star = line.find('*');
    ASSERT_NE(star, std::string::npos);
    unsigned char sum = 0;
    for (std::size_t k = 1; k < star; ++k) sum ^= static_cast<unsigned char>(line[k]);
    EXPECT_EQ(std::stoi(line.substr(star + 1), nullptr, 16), sum);
    std::vector<std::string> f;
    std::stringstream ss(line.substr(0, star));
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    const std::string type = f[0].substr(3);
    ++seen[type];
    std::size_t at;  // index of the latitude field
    if (type == "GGA")
      at = 2;
    else if (type == "RMC")
      at = 3;
    else
      continue;
    ASSERT_GT(f.size(), at + 3);
    // DDMM.MMMMMMM (1e-7 arc-minutes: 2e-9 degrees)
    double lat = std::stod(f[at].substr(0, 2)) + std::stod(f[at].substr(2)) / 60.0;
    double lon = std::stod(f[at + 2].substr(0, 3)) + std::stod(f[at + 2].substr(3)) / 60.0;
    if (f[at + 1] == "S") lat = -lat;
    if (f[at + 3] == "W") lon = -lon;
    const Expected* best = nullptr;
    double best_d = 3e-9;
    for (const Expected& e : expected_) {
      const double d =
          std::max(std::abs(e.g.latitude_deg - lat), std::abs(e.g.longitude_deg - lon));
      if (d <= best_d) {
        best_d = d;
        best = &e;
      }
    }
    EXPECT_NE(best, nullptr) << "no fused pose at this position in filter.tum";
  }
  EXPECT_GE(seen["GGA"], 3);
  EXPECT_GE(seen["RMC"], 3);
}

}  // namespace
}  // namespace geoposed
