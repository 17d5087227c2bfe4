#include "geoposed/service/gpsd_protocol.hpp"

#include <algorithm>
#include <limits>
#include <nlohmann/json.hpp>
#include <utility>

#include "geoposed/service/gpsd_requests.hpp"
#include "geoposed/service/rate.hpp"

namespace geoposed::service {
namespace {

Frame make_line(const std::string& s) { return make_frame_of(s + "\r\n"); }

}  // namespace

class GpsdProtocol::GpsdSession final : public Session {
 public:
  GpsdSession(GpsdProtocol& protocol, Link& link) : p_(protocol), link_(link) {}
  ~GpsdSession() override { leave(); }

  void greet() override { reply(version_json(p_.software_version_)); }

  void on_input(std::string_view bytes) override {
    splitter_.feed(bytes);
    std::string command;
    for (;;) {
      switch (splitter_.next(command)) {
        case GpsdRequestSplitter::Result::kNeedMore:
          return;
        case GpsdRequestSplitter::Result::kTooLong:
          link_.close("request longer than " + std::to_string(kMaxGpsdRequestBytes) + " bytes",
                      true);
          return;
        case GpsdRequestSplitter::Result::kCommand:
          link_.note_request();
          if (!handle(parse_gpsd_command(command))) return;
      }
    }
  }

  bool active() const override { return watch_.enable; }
  Frame drop_notice(std::uint64_t, std::uint64_t) override { return nullptr; }  // none in gpsd

  void on_close() override {
    if (watch_.enable) p_.watching_.fetch_sub(1, std::memory_order_relaxed);
    watch_ = {};
    leave();
  }

  const GpsdWatch& watch() const { return watch_; }
  Link& link() { return link_; }
  TimestampNs last_report_t = std::numeric_limits<TimestampNs>::min();

 private:
  /// Leaves the protocol's list of sessions (idempotent).
  void leave() {
    auto& s = p_.sessions_;
    s.erase(std::remove(s.begin(), s.end(), this), s.end());
  }

  bool reply(const std::string& line) { return link_.send(make_line(line)); }

  /// Answers one command; false when the link closed.
  bool handle(const GpsdCommand& c) {
    using Verb = GpsdCommand::Verb;
    switch (c.verb) {
      case Verb::kVersion:
        return reply(version_json(p_.software_version_));
      case Verb::kDevices:
        return reply(devices_json());
      case Verb::kDevice:
        return reply(nlohmann::json::parse(devices_json())["devices"][0].dump());
      case Verb::kWatch:
        if (c.watch_object) {
          const bool before = watch_.enable;
          watch_ = apply_watch(watch_, c);
          if (watch_.enable != before)
            (watch_.enable ? p_.watching_.fetch_add(1, std::memory_order_relaxed)
                           : p_.watching_.fetch_sub(1, std::memory_order_relaxed));
          if (watch_.enable && !reply(devices_json())) return false;
        }
        return reply(gpsd_watch_json(watch_));
      case Verb::kPoll:
        return reply(poll_json());
      case Verb::kInvalid:
        break;
    }
    return reply(gpsd_error_json(c.error));
  }

  std::string poll_json() const {
    nlohmann::ordered_json j;
    j["class"] = "POLL";
    const auto& fused = p_.fused_;
    if (fused && fused->utc_unix_ns) j["time"] = iso8601(*fused->utc_unix_ns);
    j["active"] = fused ? 1 : 0;
    j["tpv"] = nlohmann::ordered_json::array();
    j["sky"] = nlohmann::ordered_json::array();
    if (fused) j["tpv"].push_back(nlohmann::ordered_json::parse(tpv_json(*fused)));
    if (p_.last_fix_) j["sky"].push_back(nlohmann::ordered_json::parse(sky_json(*p_.last_fix_)));
    return j.dump();
  }

  GpsdProtocol& p_;
  Link& link_;
  GpsdRequestSplitter splitter_;
  GpsdWatch watch_;
};

GpsdProtocol::GpsdProtocol(std::string software_version, double rate_hz)
    : software_version_(std::move(software_version)), rate_hz_(rate_hz) {}

GpsdProtocol::~GpsdProtocol() = default;

std::unique_ptr<Session> GpsdProtocol::open(Link& link) {
  auto s = std::make_unique<GpsdSession>(*this, link);
  sessions_.push_back(s.get());
  return s;
}

Frame GpsdProtocol::last_words(const std::string& reason) const {
  return make_line(gpsd_error_json(reason));
}

void GpsdProtocol::publish(const FusedState& state) {
  fused_ = state;
  const FusedState& s = *fused_;
  std::vector<GpsdSession*> targets;
  const DurationNs gap = period_ns_of_rate(rate_hz_);
  for (GpsdSession* c : sessions_) {
    const GpsdWatch& w = c->watch();
    if (!w.enable || !(w.json || w.nmea)) continue;
    if (c->last_report_t != std::numeric_limits<TimestampNs>::min() &&
        s.pose.t_ns - c->last_report_t < gap)
      continue;
    c->last_report_t = s.pose.t_ns;
    targets.push_back(c);
  }
  if (targets.empty()) return;
  Frame json_frame, ext_frame, nmea_frame;  // each made once, for all clients
  for (GpsdSession* c : targets) {
    const GpsdWatch& w = c->watch();
    if (w.json) {
      if (!json_frame)  // no ATT for a position-only pose (before initialisation)
        json_frame = make_frame_of(tpv_json(s) + "\r\n" +
                                   (s.pose.orientation_valid ? att_json(s) + "\r\n" : ""));
      if (!c->link().send(json_frame)) continue;
      if (w.ext) {
        if (!ext_frame) ext_frame = make_line(geopose_json(s));
        if (!c->link().send(ext_frame)) continue;
      }
    }
    if (w.nmea) {
      if (!nmea_frame) {
        std::string all;
        for (const auto& line : nmea_sentences(s)) all += line;
        nmea_frame = make_frame_of(std::move(all));
      }
      c->link().send(nmea_frame);
    }
  }
}

void GpsdProtocol::publish(const GnssFix& fix) {
  last_fix_ = fix;
  std::vector<GpsdSession*> targets;
  for (GpsdSession* c : sessions_)
    if (c->watch().enable && c->watch().json) targets.push_back(c);
  if (targets.empty()) return;
  const Frame sky = make_line(sky_json(fix));
  for (GpsdSession* c : targets) c->link().send(sky);
}

}  // namespace geoposed::service
