#pragma once
// Writes a session in the format of ../shared/spec/session-format.md.

#include <array>
#include <filesystem>
#include <fstream>
#include <memory>

#include "geoposed/core/samples.hpp"
#include "geoposed/core/session.hpp"

namespace geoposed {

/// Creates SESSION/session.yaml from the metadata and writes each stream's rows as they
/// come; a stream's folder is created with its first sample. Output is deterministic:
/// the same samples give the same bytes (numbers are printed in the shortest form that
/// reads back exactly). Samples of one stream must come in non-decreasing time order.
///
/// Rows are buffered; flush() hands them to the kernel (what survives a SIGKILL). A
/// failed write (disk full, I/O error) is reported by the next write, flush() or close()
/// as an InputError naming the file; the writer stays failed. session.yaml is always
/// replaced atomically (written beside, then renamed), so a reader never sees half of it.
class SessionWriter {
 public:
  /// Throws InputError if the directory cannot be created or written.
  SessionWriter(const std::filesystem::path& dir, const SessionMetadata& metadata);
  ~SessionWriter();
  SessionWriter(const SessionWriter&) = delete;
  SessionWriter& operator=(const SessionWriter&) = delete;

  void write(const ImuSample& s);
  void write(const MagSample& s);
  /// Where the image of `frame` goes: cam0/data/<t_ns>.png (its folder is created).
  /// Images are written by geoposed::images (write_frame), so that core has no OpenCV.
  std::filesystem::path camera_image_path(const CameraFrame& frame);
  /// Writes the cam0/data.csv row of a frame whose image is at camera_image_path(frame).
  /// `frame.image_path` is ignored.
  void write(const CameraFrame& frame);
  void write(const NmeaSentence& s);
  void write(const PpsEdge& s);
  void write(const GroundTruthState& s);

  /// Hands every buffered row to the kernel. Throws InputError naming the file whose
  /// write failed (with the system's reason, e.g. "No space left on device").
  void flush();
  /// Replaces session.yaml with this metadata, atomically (session.yaml.tmp, renamed).
  void rewrite_metadata(const SessionMetadata& metadata);
  const std::filesystem::path& dir() const { return dir_; }

  /// Flushes and closes every file; further writes throw. Called by the destructor.
  void close();

 private:
  std::ofstream& stream(StreamId id);
  /// Throws InputError for `id`'s file when its stream has failed (`errno_at` : errno then).
  void check(StreamId id, int errno_at);
  std::filesystem::path dir_;
  std::array<std::unique_ptr<std::ofstream>, std::size(kAllStreams)> files_;
  bool closed_ = false;
};

/// Writes `text` to `path` atomically: to `path`.tmp, then renamed over `path`. Throws
/// InputError naming the file that could not be written or renamed.
void write_file_atomically(const std::filesystem::path& path, const std::string& text);

/// Renders session metadata as session.yaml text (what SessionWriter writes).
std::string session_yaml(const SessionMetadata& metadata);

}  // namespace geoposed
