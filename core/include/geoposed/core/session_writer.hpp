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

  /// Flushes and closes every file; further writes throw. Called by the destructor.
  void close();

 private:
  std::ofstream& stream(StreamId id);
  std::filesystem::path dir_;
  std::array<std::unique_ptr<std::ofstream>, std::size(kAllStreams)> files_;
  bool closed_ = false;
};

/// Renders session metadata as session.yaml text (what SessionWriter writes).
std::string session_yaml(const SessionMetadata& metadata);

}  // namespace geoposed
