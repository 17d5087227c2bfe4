#include "geoposed/drivers/gnss_driver.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <vector>

#include "geoposed/drivers/nmea/line_assembler.hpp"

namespace geoposed::drivers {

GnssDriver::GnssDriver(GnssDriverConfig config, GnssDriverCallbacks callbacks,
                       std::unique_ptr<PpsSource> pps, BackoffWaitFn backoff_wait)
    : config_(std::move(config)),
      callbacks_(std::move(callbacks)),
      pps_(std::move(pps)),
      backoff_wait_(std::move(backoff_wait)),
      assembler_(config_.assembler) {}

GnssDriver::~GnssDriver() { stop(); }

void GnssDriver::start() {
  stopping_ = false;
  reader_ = std::thread([this] { reader_loop(); });
  if (pps_) pps_thread_ = std::thread([this] { pps_loop(); });
}

void GnssDriver::stop() {
  {
    std::lock_guard<std::mutex> lock(stop_mutex_);
    stopping_ = true;
  }
  stop_cv_.notify_all();
  if (reader_.joinable()) reader_.join();
  if (pps_thread_.joinable()) pps_thread_.join();
}

nmea::ParserStats GnssDriver::parser_stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return assembler_.parser_stats();
}

bool GnssDriver::wait_for_stop(DurationNs d) {
  std::unique_lock<std::mutex> lock(stop_mutex_);
  return !stop_cv_.wait_for(lock, std::chrono::nanoseconds(d), [this] { return stopping_.load(); });
}

bool GnssDriver::backoff(DurationNs d) {
  if (!backoff_wait_) return wait_for_stop(d);
  return backoff_wait_(d) && !stopping_;
}

void GnssDriver::set_state(LinkState s, const std::string& detail) {
  if (state_.exchange(s) == s) return;  // logged once per change
  const std::string& path = config_.serial.path;
  switch (s) {
    case LinkState::kOpen:
      spdlog::info("gnss: {} open", path);
      break;
    case LinkState::kLost:
      spdlog::warn("gnss: {} lost ({}), reconnecting", path, detail);
      break;
    case LinkState::kCannotOpen:
      spdlog::warn("gnss: cannot open {}, retrying", detail);
      break;
    case LinkState::kClosed:
      spdlog::info("gnss: {} closed", path);
      break;
  }
}

void GnssDriver::reader_loop() {
  SerialPort port(config_.serial);
  nmea::LineAssembler lines(config_.max_line_length);
  std::vector<GnssFix> fixes;
  std::vector<char> buffer(4096);
  DurationNs delay_ns = config_.min_backoff_ns;
  auto emit = [&] {
    for (const GnssFix& f : fixes)
      if (callbacks_.on_fix) callbacks_.on_fix(f);
    fixes.clear();
  };
  while (!stopping_) {
    if (!port.is_open()) {
      std::string error;
      if (!port.open(error)) {
        ++open_failures_;
        set_state(LinkState::kCannotOpen, error);
        if (!backoff(delay_ns)) break;
        delay_ns = std::min(delay_ns * 2, config_.max_backoff_ns);
        continue;
      }
      ++opens_;
      delay_ns = config_.min_backoff_ns;
      lines.reset();
      set_state(LinkState::kOpen, {});
    }
    const SerialPort::ReadResult r =
        port.read(buffer.data(), buffer.size(), config_.poll_timeout_ms);
    if (r.status == SerialPort::ReadStatus::kData) {
      std::lock_guard<std::mutex> lock(mutex_);
      lines.feed(std::string_view(buffer.data(), r.bytes), r.rx_ns,
                 [&](std::string_view line, TimestampNs rx_ns) {
                   NmeaSentence s{rx_ns, std::string(line)};
                   if (callbacks_.on_sentence) callbacks_.on_sentence(s);
                   assembler_.add_sentence(s, fixes);
                 });
      emit();
    } else if (r.status == SerialPort::ReadStatus::kHangup ||
               r.status == SerialPort::ReadStatus::kError) {
      ++hangups_;
      port.close();
      lines.reset();
      set_state(LinkState::kLost, r.error ? std::strerror(r.error) : "hang-up");
      if (!backoff(delay_ns)) break;
    }
  }
  std::lock_guard<std::mutex> lock(mutex_);
  assembler_.flush(fixes);
  emit();
  port.close();
  state_ = LinkState::kClosed;
}

void GnssDriver::pps_loop() {
  bool failing = false;
  while (!stopping_) {
    std::optional<PpsEdge> edge = pps_->wait(200'000'000);
    if (!edge) {
      const std::string err = pps_->last_error();
      if (!err.empty() && !failing) spdlog::warn("gnss: PPS: {}", err);
      failing = !err.empty();
      if (failing && !backoff(config_.min_backoff_ns)) break;
      continue;
    }
    failing = false;
    std::lock_guard<std::mutex> lock(mutex_);
    assembler_.add_pps(*edge);
    if (callbacks_.on_pps) callbacks_.on_pps(*edge);
  }
}

}  // namespace geoposed::drivers
