#include "geoposed/recorder/session_recorder.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <vector>

#include "geoposed/core/error.hpp"
#include "geoposed/drivers/nmea/epoch_assembler.hpp"
#include "geoposed/images/session_images.hpp"

namespace geoposed::recorder {

const char* to_string(RecordedOrigin origin) {
  switch (origin) {
    case RecordedOrigin::kNone:
      return "none";
    case RecordedOrigin::kConfig:
      return "config";
    case RecordedOrigin::kFirstFix:
      return "first_gnss_fix";
  }
  return "none";
}

StreamId stream_of(const Sample& sample) {
  struct Visitor {
    StreamId operator()(const ImuSample&) const { return StreamId::kImu0; }
    StreamId operator()(const MagSample&) const { return StreamId::kMag0; }
    StreamId operator()(const CameraFrame&) const { return StreamId::kCam0; }
    StreamId operator()(const NmeaSentence&) const { return StreamId::kGnss0; }
    StreamId operator()(const PpsEdge&) const { return StreamId::kPps0; }
    StreamId operator()(const GroundTruthState&) const { return StreamId::kGroundTruth; }
  };
  return std::visit(Visitor{}, sample);
}

namespace {
drivers::nmea::EpochAssemblerConfig origin_assembler_config() {
  drivers::nmea::EpochAssemblerConfig c;
  c.idle_complete_ns = drivers::nmea::kPipelineIdleCompleteNs;  // as the fusion stage
  return c;
}
}  // namespace

SessionRecorder::SessionRecorder(const std::filesystem::path& dir, SessionRecorderConfig config)
    : config_(std::move(config)), metadata_(config_.metadata), writer_(dir, metadata_) {
  if (metadata_.origin) {
    origin_source_ = RecordedOrigin::kConfig;
  } else {
    nmea_ = std::make_unique<drivers::nmea::EpochAssembler>(origin_assembler_config());
  }
  if (config_.sync) {
    dir_fd_ = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dir_fd_ < 0) throw InputError(dir, std::string("cannot open: ") + std::strerror(errno));
  }
}

SessionRecorder::~SessionRecorder() {
  try {
    close();
  } catch (...) {
  }
  if (dir_fd_ >= 0) ::close(dir_fd_);
}

template <typename F>
void SessionRecorder::guarded(F&& f) {
  if (failed() || closed_) return;
  try {
    f();
  } catch (const InputError& e) {
    error_ = e.what();
    throw;
  } catch (const std::exception& e) {  // filesystem_error and the like: still a write error
    error_ = e.what();
    throw InputError(writer_.dir(), e.what());
  }
}

void SessionRecorder::write_row(const Sample& sample) {
  std::visit(
      [&](const auto& s) {
        using T = std::decay_t<decltype(s)>;
        if constexpr (std::is_same_v<T, CameraFrame>) {
          throw InputError(writer_.dir() / "cam0", "a camera frame without its image");
        } else {
          writer_.write(s);
        }
      },
      sample);
  ++counts_.rows[static_cast<int>(stream_of(sample))];
}

void SessionRecorder::record(const Sample& sample, TimestampNs now) {
  guarded([&] {
    write_row(sample);
    watch_for_origin(sample);
    if (!last_flush_) last_flush_ = now;
    if (now - *last_flush_ >= config_.flush_period_ns) flush(now);
  });
}

void SessionRecorder::record(const CameraFrame& frame, const cv::Mat& image, TimestampNs now) {
  guarded([&] {
    write_frame(writer_, frame, image);  // the image renamed into place, then the row
    ++counts_.rows[static_cast<int>(StreamId::kCam0)];
    ++counts_.images;
    if (!last_flush_) last_flush_ = now;
    if (now - *last_flush_ >= config_.flush_period_ns) flush(now);
  });
}

void SessionRecorder::tick(TimestampNs now) {
  guarded([&] {
    if (!last_flush_) last_flush_ = now;
    if (now - *last_flush_ >= config_.flush_period_ns) flush(now);
  });
}

void SessionRecorder::flush(TimestampNs now) {
  writer_.flush();
  if (dir_fd_ >= 0 && ::syncfs(dir_fd_) != 0)
    throw InputError(writer_.dir(), std::string("syncfs failed: ") + std::strerror(errno));
  last_flush_ = now;
  ++counts_.flushes;
}

void SessionRecorder::close() {
  if (failed() && !closed_) {  // keep what the other files hold; the error is known
    closed_ = true;
    try {
      writer_.close();
    } catch (const std::exception&) {
    }
    return;
  }
  guarded([&] {
    closed_ = true;
    writer_.close();
    ++counts_.flushes;
    if (dir_fd_ >= 0 && ::syncfs(dir_fd_) != 0)
      throw InputError(writer_.dir(), std::string("syncfs failed: ") + std::strerror(errno));
  });
}

void SessionRecorder::watch_for_origin(const Sample& sample) {
  if (!nmea_) return;
  std::vector<GnssFix> fixes;
  if (const auto* s = std::get_if<NmeaSentence>(&sample)) {
    nmea_->add_sentence(*s, fixes);
  } else {
    nmea_->tick(timestamp_of(sample), fixes);
  }
  for (const GnssFix& fix : fixes) {
    const Geodetic& p = fix.position;
    if (fix.mode != GnssFixMode::k3D || !fix.height_known || !std::isfinite(p.latitude_deg) ||
        !std::isfinite(p.longitude_deg) || !std::isfinite(p.height_m))
      continue;
    metadata_.origin = p;
    origin_source_ = RecordedOrigin::kFirstFix;
    writer_.rewrite_metadata(metadata_);
    nmea_.reset();
    return;
  }
}

}  // namespace geoposed::recorder
