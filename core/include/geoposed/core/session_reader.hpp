#pragma once
// Streaming reader: all streams of a session merged into one time-ordered sequence.

#include <array>
#include <cstddef>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "geoposed/core/samples.hpp"
#include "geoposed/core/session.hpp"
#include "geoposed/core/stream_rows.hpp"

namespace geoposed {

/// Per-stream counts, as `geoposed session info` reports them.
struct StreamStats {
  std::size_t samples = 0;
  std::size_t skipped = 0;
  std::map<std::string, std::size_t> skipped_by_reason;
  TimestampNs first_ns = 0;
  TimestampNs last_ns = 0;
  /// Mean rate over the stream: (samples - 1) / (last - first), 0 with fewer than 2.
  double mean_rate_hz() const;
};

/// Reads a session's streams lazily and merges them by timestamp (ties broken in
/// kAllStreams order, then file order), so memory does not grow with session length:
/// per stream, the head row and one row of lookahead are held. Rows that are malformed,
/// whose timestamp decreases, or whose timestamp is an outlier (a single row far beyond
/// the rows around it) are skipped and recorded; the reader never aborts for them.
/// Images are not decoded (geoposed::images' load_image does that).
class SessionReader {
 public:
  struct Options {
    bool include_ground_truth = true;
    /// At most this many SkippedRow records are kept (counts are always exact).
    std::size_t max_recorded_skips = 1000;
  };

  explicit SessionReader(SessionLayout layout);
  SessionReader(SessionLayout layout, Options options);
  ~SessionReader();
  SessionReader(SessionReader&&) noexcept;
  SessionReader& operator=(SessionReader&&) noexcept;

  const SessionLayout& layout() const { return layout_; }

  /// The next sample in time order, or nullopt at the end of every stream.
  std::optional<Sample> next();

  /// Counts so far (final once next() has returned nullopt).
  const StreamStats& stats(StreamId id) const;
  const std::vector<SkippedRow>& skipped_rows() const { return skipped_; }

 private:
  class StreamCursor;
  void record_skip(StreamId id, const SkippedRow& row);
  void advance(std::size_t cursor);

  SessionLayout layout_;
  Options options_;
  std::vector<std::unique_ptr<StreamCursor>> cursors_;  // one per stream read
  std::vector<std::optional<Sample>> heads_;            // each cursor's next sample
  std::array<StreamStats, std::size(kAllStreams)> stats_{};
  std::vector<SkippedRow> skipped_;
};

/// Reads a whole ground-truth stream (e.g. for benchmarking). Skipped rows are appended
/// to `skipped` when given.
std::vector<GroundTruthState> read_ground_truth(const SessionLayout& layout,
                                                std::vector<SkippedRow>* skipped = nullptr);

}  // namespace geoposed
