#pragma once
// SessionRecorder: live samples written into a session (../shared/spec/session-format.md)
// through core's SessionWriter, so that the session is readable while it is written and
// a killed recorder loses at most the last flush period. A plain, single-threaded object:
// every call takes the current time (`now`, host clock) instead of reading a clock, so the
// flush cadence is tested on a fake clock; Recording runs it on its writer thread.
//
// Invariants:
//  - session.yaml exists from the constructor on (the calibration, and the origin when
//    the configuration gives one); when it gives none, the position of the first 3D
//    GNSS fix decoded from the recorded NMEA becomes the origin and session.yaml is
//    replaced atomically (written beside, renamed) at that moment;
//  - rows are handed to the kernel at least every `flush_period_ns` of `now` (record()
//    and tick() flush when due), and by close();
//  - an image is written under a temporary name and renamed into place before its
//    cam0/data.csv row is written (geoposed::images' write_frame): a row never names a
//    missing or partial image;
//  - the first write error (disk full, I/O error) throws InputError naming the file; the
//    recorder is failed from then on (failed(), error()) and every later call is a no-op
//    but close(), which still closes the files (keeping what the others hold).

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "geoposed/core/samples.hpp"
#include "geoposed/core/session.hpp"
#include "geoposed/core/session_writer.hpp"

namespace cv {
class Mat;
}

namespace geoposed::drivers::nmea {
class EpochAssembler;
}

namespace geoposed::recorder {

struct SessionRecorderConfig {
  SessionMetadata metadata;  ///< calibration; origin when the configuration gives one
  /// Rows reach the kernel at least this often (half the 1 s the format promises, so
  /// that the writer thread's wake-ups and its queue fit in the rest).
  DurationNs flush_period_ns = 500'000'000;
  /// Also syncfs() the session's filesystem at each flush, so that a power loss, not
  /// only a killed process, loses at most about a flush period. Off in unit tests.
  bool sync = false;
};

/// Where the session's origin came from.
enum class RecordedOrigin { kNone, kConfig, kFirstFix };
/// "none", "config", "first_gnss_fix".
const char* to_string(RecordedOrigin origin);

/// The counts of what was written.
struct RecorderCounts {
  std::array<std::uint64_t, std::size(kAllStreams)> rows{};  ///< by StreamId
  std::uint64_t images = 0;
  std::uint64_t flushes = 0;
  std::uint64_t rows_of(StreamId id) const { return rows[static_cast<int>(id)]; }
};

/// The stream a sample belongs to.
StreamId stream_of(const Sample& sample);

class SessionRecorder {
 public:
  /// Creates DIR (and its session.yaml). Throws InputError naming what cannot be written.
  SessionRecorder(const std::filesystem::path& dir, SessionRecorderConfig config);
  ~SessionRecorder();
  SessionRecorder(const SessionRecorder&) = delete;
  SessionRecorder& operator=(const SessionRecorder&) = delete;

  /// Writes a sample's row (a camera frame without an image is refused: InputError).
  void record(const Sample& sample, TimestampNs now);
  /// Writes a camera frame: its image (renamed into place), then its row.
  void record(const CameraFrame& frame, const cv::Mat& image, TimestampNs now);
  /// Flushes when the last flush is `flush_period_ns` old (the first call starts the clock).
  void tick(TimestampNs now);
  /// Flushes and closes every file. Idempotent; throws InputError as the writes do.
  void close();

  const RecorderCounts& counts() const { return counts_; }
  const std::optional<Geodetic>& origin() const { return metadata_.origin; }
  RecordedOrigin origin_source() const { return origin_source_; }
  bool failed() const { return !error_.empty(); }
  const std::string& error() const { return error_; }
  const std::filesystem::path& dir() const { return writer_.dir(); }

 private:
  template <typename F>
  void guarded(F&& f);
  void write_row(const Sample& sample);
  void flush(TimestampNs now);
  void watch_for_origin(const Sample& sample);

  SessionRecorderConfig config_;
  SessionMetadata metadata_;
  SessionWriter writer_;
  std::unique_ptr<drivers::nmea::EpochAssembler> nmea_;  // until the origin is known
  RecordedOrigin origin_source_ = RecordedOrigin::kNone;
  RecorderCounts counts_;
  std::optional<TimestampNs> last_flush_;
  int dir_fd_ = -1;  // for syncfs
  bool closed_ = false;
  std::string error_;
};

}  // namespace geoposed::recorder
