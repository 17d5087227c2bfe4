#pragma once
// StreamRows: the rows of one stream's data file (imu0/mag0/pps0/cam0/ground-truth
// data.csv, gnss0/nmea.txt; ../shared/spec/session-format.md) read from any std::istream
// and turned into samples in time order. It owns the rules of each row type and of time
// order; SessionReader reads each stream file through one (and owns the merge). Tests and
// the fuzz harness feed it from memory, so the row rules have a single implementation.
//
// Time order: a row is handed out only once the row after it has been read (one row of
// lookahead, so memory does not grow with the file). When row k+1 goes back before row
// k, the row before them decides which one is wrong: if t[k+1] >= t[k-1], row k was a
// spike (one far-off timestamp) and is skipped as a "timestamp outlier"; otherwise row
// k+1 is skipped as "timestamp decreases" (as is every later row before t[k-1]: a clock
// that stepped back). The first row has no row before it: it is a spike if the next two
// rows (or all there are, when fewer) are before it.
//
// Invariants: read() never throws for a row's content; every data row (not blank, not a
// '#' comment) is either handed out as a sample or reported once to the skip function
// with a reason; the timestamps handed out never decrease.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <optional>
#include <string>
#include <string_view>

#include "geoposed/core/samples.hpp"
#include "geoposed/core/session.hpp"

namespace geoposed {

/// A row the reader could not use, with where it is and why.
struct SkippedRow {
  std::filesystem::path file;
  std::size_t line = 0;
  std::string reason;  ///< a short category, e.g. "timestamp decreases" or "timestamp
                       ///< outlier" (counted by it)
  std::string detail;  ///< the specifics, e.g. which field and what it held
};

class StreamRows {
 public:
  using SkipFn = std::function<void(const SkippedRow&)>;

  /// Rows of stream `id` from `in` (which must outlive this). `dir` is the stream's
  /// folder (camera rows name files in dir/data); `file` names the rows in SkippedRow.
  StreamRows(StreamId id, std::filesystem::path dir, std::filesystem::path file, std::istream& in);

  StreamId id() const { return id_; }
  const std::filesystem::path& path() const { return path_; }

  /// The next good sample, or nullopt at the end of the input. Bad rows go to `skip`.
  /// Called again after the end, it goes on from there (a file that grows while it is
  /// read: a session being recorded).
  std::optional<Sample> read(const SkipFn& skip);

 private:
  /// A parsed row not handed out yet.
  struct Row {
    Sample sample;
    TimestampNs t = 0;
    std::size_t line = 0;
  };

  std::optional<Row> next_row(const SkipFn& skip);
  bool pending_is_spike(const Row& next, const SkipFn& skip);
  std::optional<Sample> emit();
  std::optional<Sample> parse(std::string_view row, std::string& reason, std::string& detail) const;
  std::optional<Sample> parse_nmea(std::string_view row, std::string& reason,
                                   std::string& detail) const;

  StreamId id_;
  std::filesystem::path dir_;
  std::filesystem::path path_;
  std::istream& in_;
  std::string line_;  // reused for every line read
  std::size_t line_no_ = 0;
  std::optional<Row> pending_;      // read, in order with the rows before it, not handed out
  std::optional<Row> pushed_back_;  // read ahead to judge the first row, not yet looked at
  bool have_last_ = false;
  TimestampNs last_t_ = 0;  // the last row handed out
  std::uint64_t frames_ = 0;
  std::uint64_t pps_ = 0;
};

}  // namespace geoposed
