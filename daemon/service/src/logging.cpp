#include "geoposed/service/logging.hpp"

#include <google/protobuf/stubs/logging.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/sinks/systemd_sink.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>

#include <cstdio>
#include <cstdlib>

namespace geoposed::service {
namespace {

/// $JOURNAL_STREAM is "DEV:INODE" of the journal stream stderr was connected to.
bool stderr_is_journal() {
  const char* js = std::getenv("JOURNAL_STREAM");
  if (!js) return false;
  unsigned long long dev = 0, ino = 0;
  if (std::sscanf(js, "%llu:%llu", &dev, &ino) != 2) return false;
  struct stat st {};
  if (fstat(2, &st) != 0) return false;
  return static_cast<unsigned long long>(st.st_dev) == dev &&
         static_cast<unsigned long long>(st.st_ino) == ino;
}

void protobuf_log(google::protobuf::LogLevel level, const char* file, int line,
                  const std::string& message) {
  if (level >= google::protobuf::LOGLEVEL_FATAL) {
    spdlog::error("protobuf: {} ({}:{})", message, file ? file : "?", line);
  } else {
    spdlog::debug("protobuf: {} ({}:{})", message, file ? file : "?", line);
  }
}

}  // namespace

void install_protobuf_log_handler() { google::protobuf::SetLogHandler(&protobuf_log); }

void configure_logging(const std::string& level, int to_journal) {
  const bool journal = to_journal < 0 ? stderr_is_journal() : to_journal > 0;
  std::shared_ptr<spdlog::logger> logger;
  if (journal) {
    logger = std::make_shared<spdlog::logger>("geoposed",
                                              std::make_shared<spdlog::sinks::systemd_sink_mt>());
    logger->set_pattern("%v");  // the journal stamps and prioritises
  } else {
    logger = spdlog::stderr_color_mt("geoposed");
  }
  logger->set_level(spdlog::level::from_str(level));
  spdlog::set_default_logger(logger);
  install_protobuf_log_handler();
}

bool LogRateLimiter::allow(const std::string& key, std::uint64_t* suppressed) {
  const TimestampNs now = now_();
  std::lock_guard lock(mu_);
  Entry& e = entries_[key];
  if (e.count == 0 || now - e.window_start >= period_ns_) {
    e.window_start = now;
    e.count = 0;
  }
  if (e.count < burst_) {
    ++e.count;
    if (suppressed) *suppressed = e.suppressed;
    e.suppressed = 0;
    return true;
  }
  ++e.suppressed;
  return false;
}

}  // namespace geoposed::service
