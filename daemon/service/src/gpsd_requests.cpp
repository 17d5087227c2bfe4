#include "geoposed/service/gpsd_requests.hpp"

#include <algorithm>
#include <nlohmann/json.hpp>

namespace geoposed::service {

GpsdRequestSplitter::Result GpsdRequestSplitter::next(std::string& command) {
  if (failed_) return Result::kTooLong;
  const std::size_t start = buffer_.find_first_not_of(" \t\r\n;");
  if (start == std::string::npos) {
    buffer_.clear();
    scanned_ = 0;
    return Result::kNeedMore;
  }
  // (bytes before scanned_ hold no separator: each byte is searched once, not once per read)
  const std::size_t end = buffer_.find_first_of(";\n", std::max(start, scanned_));
  if (end == std::string::npos) {
    if (buffer_.size() > kMaxGpsdRequestBytes) {
      failed_ = true;
      return Result::kTooLong;
    }
    buffer_.erase(0, start);
    scanned_ = buffer_.size();
    return Result::kNeedMore;
  }
  command.assign(buffer_, start, end - start);
  buffer_.erase(0, end + 1);
  scanned_ = 0;
  while (!command.empty() && (command.back() == '\r' || command.back() == ' ')) command.pop_back();
  return Result::kCommand;
}

GpsdCommand parse_gpsd_command(std::string_view command) {
  GpsdCommand c;
  const std::size_t eq = command.find('=');
  const std::string_view verb = command.substr(0, eq);
  if (verb == "?VERSION") {
    c.verb = GpsdCommand::Verb::kVersion;
  } else if (verb == "?DEVICES") {
    c.verb = GpsdCommand::Verb::kDevices;
  } else if (verb == "?DEVICE") {
    c.verb = GpsdCommand::Verb::kDevice;
  } else if (verb == "?POLL") {
    c.verb = GpsdCommand::Verb::kPoll;
  } else if (verb == "?WATCH") {
    c.verb = GpsdCommand::Verb::kWatch;
    if (eq != std::string_view::npos) {
      const std::string_view arg = command.substr(eq + 1);
      const auto j = nlohmann::json::parse(arg, nullptr, false);
      if (j.is_discarded() || !j.is_object()) {
        c.verb = GpsdCommand::Verb::kInvalid;
        c.error = "Invalid WATCH: " + std::string(arg);
        return c;
      }
      c.watch_object = true;
      auto flag = [&](const char* key, std::optional<bool>& out) {
        if (!j.contains(key)) return;
        const auto& v = j[key];
        out = v.is_boolean() ? v.get<bool>() : (v.is_number() && v.get<double>() != 0);
      };
      flag("enable", c.enable);
      flag("json", c.json);
      flag("nmea", c.nmea);
      flag("raw", c.raw);
      flag("geoposed", c.geoposed);
    }
  } else {
    c.error = "Unrecognized request '" + std::string(command.substr(0, 64)) + "'";
  }
  return c;
}

GpsdWatch apply_watch(GpsdWatch w, const GpsdCommand& c) {
  if (c.verb != GpsdCommand::Verb::kWatch || !c.watch_object) return w;
  const bool before = w.enable;
  if (c.enable) w.enable = *c.enable;
  if (c.json) w.json = *c.json;
  if (c.nmea) w.nmea = *c.nmea;
  const bool raw = c.raw.value_or(false);
  if (raw) w.nmea = true;  // raw device data: ours is NMEA generated from the fused state
  if (c.geoposed) w.ext = *c.geoposed;
  // gpsd: enabling without naming a format means JSON.
  if (w.enable && !before && !c.json && !c.nmea && !raw) w.json = true;
  return w;
}

std::string gpsd_watch_json(const GpsdWatch& w) {
  nlohmann::ordered_json j;
  j["class"] = "WATCH";
  j["enable"] = w.enable;
  j["json"] = w.json;
  j["nmea"] = w.nmea;
  j["raw"] = 0;
  j["scaled"] = false;
  j["timing"] = false;
  j["split24"] = false;
  j["pps"] = false;
  return j.dump();
}

std::string gpsd_error_json(const std::string& message) {
  nlohmann::ordered_json j;
  j["class"] = "ERROR";
  j["message"] = message;
  // The message may quote the client's bytes: nlohmann's default handler would throw
  // type_error.316 on invalid UTF-8 (issue 16: one byte ended the loop).
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace geoposed::service
