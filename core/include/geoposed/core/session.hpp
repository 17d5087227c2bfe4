#pragma once
// A sensor session on disk (../shared/spec/session-format.md): its layout and metadata.

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "geoposed/core/calibration.hpp"
#include "geoposed/core/geodesy.hpp"

namespace geoposed {

/// The streams a session can hold, in the order the reader breaks timestamp ties.
enum class StreamId { kImu0, kMag0, kGnss0, kPps0, kCam0, kGroundTruth };

inline constexpr StreamId kAllStreams[] = {StreamId::kImu0,  StreamId::kMag0,
                                           StreamId::kGnss0, StreamId::kPps0,
                                           StreamId::kCam0,  StreamId::kGroundTruth};

/// The stream's folder name: "imu0", "mag0", "gnss0", "pps0", "cam0",
/// "state_groundtruth_estimate0".
const char* folder_name(StreamId id);
/// The stream's data file below its folder: "data.csv", or "nmea.txt" for gnss0.
const char* data_file_name(StreamId id);

/// What session.yaml (or, for a plain EuRoC folder, its sensor.yaml files) says.
struct SessionMetadata {
  std::string name;
  std::optional<Geodetic> origin;  ///< geodetic origin of W, when the session has one
  SessionCalibration calibration;
};

/// Where a session's files are and what it says about itself.
struct SessionLayout {
  std::filesystem::path root;     ///< the session directory
  bool plain_euroc = false;       ///< no session.yaml: calibration from sensor.yaml files
  std::vector<StreamId> streams;  ///< streams present, in kAllStreams order
  /// Each present stream's folder: root/<name> if it has its data file, else
  /// root/mav0/<name>. Indexed by StreamId; empty for absent streams.
  std::array<std::filesystem::path, std::size(kAllStreams)> stream_dirs;
  SessionMetadata metadata;
  std::vector<std::string> notes;  ///< non-fatal remarks (unknown keys)

  bool has(StreamId id) const { return !stream_dirs[static_cast<int>(id)].empty(); }
  const std::filesystem::path& stream_dir(StreamId id) const {
    return stream_dirs[static_cast<int>(id)];
  }
  std::filesystem::path data_file(StreamId id) const { return stream_dir(id) / data_file_name(id); }
};

/// Opens a session directory and reads its metadata. Throws InputError naming the file
/// and key when the session is unusable (no such directory, bad session.yaml, missing
/// calibration for a present stream, ground truth without an origin).
SessionLayout open_session(const std::filesystem::path& dir);

/// Reads session.yaml's `text` (named `file` in errors) into `layout`'s metadata and
/// notes, checked against the streams `layout` holds (a present stream needs its
/// calibration block; ground truth needs the origin). open_session() does this with the
/// file's contents; the fuzz harness gives it text. Throws InputError as open_session.
void read_session_yaml(SessionLayout& layout, const std::string& text,
                       const std::filesystem::path& file);

}  // namespace geoposed
