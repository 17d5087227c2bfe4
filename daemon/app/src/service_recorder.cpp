#include "geoposed/app/service_recorder.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <ctime>
#include <opencv2/core/mat.hpp>

#include "geoposed/core/error.hpp"
#include "geoposed/recorder/recording.hpp"

namespace geoposed::app {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::int64_t unix_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

service::RecordOutcome refused(std::string why) {
  service::RecordOutcome o;
  o.error = std::move(why);
  return o;
}

}  // namespace

std::string recording_name(std::int64_t unix_ns) {
  const std::time_t t = static_cast<std::time_t>(unix_ns / 1'000'000'000);
  std::tm tm{};
  ::gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%dT%H%M%SZ", &tm);
  return buf;
}

ServiceRecorder::ServiceRecorder(ServiceRecorderOptions options) : options_(std::move(options)) {}

ServiceRecorder::~ServiceRecorder() { stop(); }

void ServiceRecorder::start() {
  thread_ = std::thread([this] { run(); });
  if (!options_.config.start) return;
  service::RecordCommand c;
  c.action = service::RecordCommand::Action::kStart;
  request(c, [this](service::RecordOutcome o) {
    if (o.ok) return;
    spdlog::error("record.start: the recording did not start: {}", o.error);
    std::lock_guard lock(mutex_);
    report_.error = o.error;
    report_.stopped_by = "failed to start";
  });
}

void ServiceRecorder::stop() {
  {
    std::lock_guard lock(mutex_);
    if (stopping_) return;
    stopping_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void ServiceRecorder::offer(const Sample& sample) {
  if (!active_.load(std::memory_order_acquire)) return;
  if (std::holds_alternative<CameraFrame>(sample)) return;  // recorded with its image only
  std::lock_guard lock(tap_mutex_);
  if (tap_) tap_->offer(sample);
}

void ServiceRecorder::offer(const CameraFrame& frame, const cv::Mat& image) {
  if (!active_.load(std::memory_order_acquire)) return;
  std::lock_guard lock(tap_mutex_);
  if (tap_) tap_->offer(frame, image);
}

void ServiceRecorder::request(service::RecordCommand command,
                              std::function<void(service::RecordOutcome)> reply) {
  {
    std::lock_guard lock(mutex_);
    if (!stopping_) {
      requests_.push_back({std::move(command), std::move(reply)});
      wake_.notify_all();
      return;
    }
  }
  reply(refused("the service is stopping"));
}

service::RecordingReport ServiceRecorder::report() const {
  std::lock_guard lock(mutex_);
  return report_;
}

void ServiceRecorder::run() {
  for (;;) {
    std::deque<Request> requests;
    bool stopping = false;
    {
      std::unique_lock lock(mutex_);
      wake_.wait_for(lock, options_.refresh, [&] { return stopping_ || !requests_.empty(); });
      requests.swap(requests_);
      stopping = stopping_;
    }
    for (Request& r : requests) {
      const bool start = r.command.action == service::RecordCommand::Action::kStart;
      service::RecordOutcome o = start ? begin(r.command.directory) : end("request");
      if (o.ok && !start) o.ok = o.recording && o.recording->error.empty();
      if (!o.ok && o.error.empty() && o.recording) o.error = o.recording->error;
      r.reply(std::move(o));
    }
    if (current_ && current_->failed()) end("write error");
    if (current_ && options_.config.max_duration_s &&
        std::chrono::duration<double>(Clock::now() - started_at_).count() >=
            *options_.config.max_duration_s)
      end("max_duration_s");
    refresh_report();
    if (stopping) {
      if (current_) end("service stopped");
      std::deque<Request> late;
      {
        std::lock_guard lock(mutex_);
        late.swap(requests_);
      }
      for (Request& r : late) r.reply(refused("the service is stopping"));
      return;
    }
  }
}

namespace {

service::RecordingReport report_of(const recorder::RecordingStats& st, const fs::path& dir,
                                   double duration_s) {
  service::RecordingReport r;
  r.directory = dir.string();
  for (StreamId id : kAllStreams) {
    const int i = static_cast<int>(id);
    if (st.offered[i] == 0 && st.counts.rows[i] == 0) continue;
    r.streams.push_back({folder_name(id), st.counts.rows[i], st.offered[i], st.dropped[i]});
    r.dropped += st.dropped[i];
  }
  r.images = st.counts.images;
  r.duration_s = duration_s;
  r.error = st.error;
  return r;
}

}  // namespace

service::RecordOutcome ServiceRecorder::begin(const std::string& requested) {
  if (current_)
    return refused("already recording into " + current_dir_.string() +
                   " (geoposectl record stop first)");
  fs::path dir = requested;
  if (dir.empty()) {
    if (options_.config.directory.empty())
      return refused(
          "no directory: give one (geoposectl record start --out DIR) or set "
          "record.directory in " +
          options_.config_file.string());
    const fs::path base = fs::path(options_.config.directory) / recording_name(unix_now_ns());
    dir = base;
    for (int n = 2; fs::exists(dir); ++n) dir = base.string() + "-" + std::to_string(n);
  }
  if (!dir.is_absolute()) return refused(dir.string() + ": not an absolute path");
  std::error_code ec;
  if (fs::exists(dir / "session.yaml", ec))
    return refused((dir / "session.yaml").string() + ": exists: the directory holds a session");
  std::shared_ptr<recorder::Recording> rec;
  try {
    recorder::SessionRecorderConfig rc;
    rc.metadata = options_.metadata();
    rc.sync = options_.sync;
    recorder::RecordingOptions ro;
    ro.queue_capacity = options_.config.queue;
    rec = std::make_shared<recorder::Recording>(
        std::make_unique<recorder::SessionRecorder>(dir, std::move(rc)), ro);
  } catch (const std::exception& e) {  // InputError names the file; filesystem_error its path
    return refused(e.what());
  }
  rec->start();
  current_ = rec;
  current_dir_ = dir;
  started_at_ = Clock::now();
  {
    std::lock_guard lock(tap_mutex_);
    tap_ = rec;
  }
  active_.store(true, std::memory_order_release);
  spdlog::info("recording {} into {}{}", options_.devices, dir.string(),
               options_.config.max_duration_s
                   ? fmt::format(" for at most {} s", *options_.config.max_duration_s)
                   : "");
  refresh_report();
  service::RecordOutcome o;
  o.ok = true;
  o.recording = report();
  return o;
}

service::RecordOutcome ServiceRecorder::end(const std::string& why) {
  if (!current_) {
    const service::RecordingReport last = report();
    if (!last.error.empty() && !last.directory.empty())
      return refused("not recording (the last recording, " + last.directory +
                     ", ended: " + last.error + ")");
    return refused("not recording");
  }
  {
    std::lock_guard lock(tap_mutex_);
    tap_.reset();
    active_.store(false, std::memory_order_release);
  }
  const bool ok = current_->stop();  // drains the queue, closes (flush + sync)
  const double duration_s = std::chrono::duration<double>(Clock::now() - started_at_).count();
  service::RecordingReport r = report_of(current_->stats(), current_dir_, duration_s);
  r.stopped_by = why;
  std::uint64_t rows = 0;
  for (const auto& s : r.streams) rows += s.rows;
  if (ok)
    spdlog::info("recording into {} stopped ({}): {} rows, {} images, {} dropped in {:.1f} s",
                 r.directory, why, rows, r.images, r.dropped, duration_s);
  else
    spdlog::error(
        "recording into {} ended by a write error after {} rows: {}; the service "
        "goes on",
        r.directory, rows, r.error);
  current_.reset();
  {
    std::lock_guard lock(mutex_);
    report_ = r;
  }
  service::RecordOutcome o;
  o.ok = true;
  o.recording = std::move(r);
  return o;
}

void ServiceRecorder::refresh_report() {
  if (!current_) return;
  service::RecordingReport r =
      report_of(current_->stats(), current_dir_,
                std::chrono::duration<double>(Clock::now() - started_at_).count());
  r.active = true;
  std::lock_guard lock(mutex_);
  report_ = std::move(r);
}

}  // namespace geoposed::app
