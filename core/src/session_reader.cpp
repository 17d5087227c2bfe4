#include "geoposed/core/session_reader.hpp"

#include <utility>

#include "geoposed/core/error.hpp"
#include "text.hpp"

namespace geoposed {
namespace fs = std::filesystem;

double StreamStats::mean_rate_hz() const {
  if (samples < 2 || last_ns <= first_ns) return 0.0;
  return static_cast<double>(samples - 1) / to_seconds(last_ns - first_ns);
}

/// Reads one stream's data file row by row and turns rows into samples. It owns the
/// rules of each row type; the reader owns the merge.
///
/// Time order: a row is handed out only once the row after it has been read (one row of
/// lookahead, so memory does not grow with the file). When row k+1 goes back before row
/// k, the row before them decides which one is wrong: if t[k+1] >= t[k-1], row k was a
/// spike (one far-off timestamp) and is skipped as a "timestamp outlier"; otherwise row
/// k+1 is skipped as "timestamp decreases" (as is every later row before t[k-1]: a clock
/// that stepped back). The first row has no row before it: it is a spike if the next two
/// rows (or all there are, when fewer) are before it.
class SessionReader::StreamCursor {
 public:
  StreamCursor(StreamId id, const fs::path& dir)
      : id_(id), dir_(dir), path_(dir / data_file_name(id)), in_(path_) {
    if (!in_) throw InputError(path_, "cannot open");
  }

  StreamId id() const { return id_; }
  const fs::path& path() const { return path_; }

  /// The next good sample, or nullopt at end of file. Bad rows go to `skip`.
  template <typename SkipFn>
  std::optional<Sample> read(SkipFn&& skip) {
    // A file that grows while it is read (a session being recorded): go on from EOF.
    if (in_.eof()) in_.clear();
    for (;;) {
      std::optional<Row> next = next_row(skip);
      if (!pending_) {
        if (!next) return std::nullopt;
        pending_ = std::move(next);
        continue;
      }
      if (!next || next->t >= pending_->t) {  // pending_ is in order: hand it out
        std::optional<Sample> out = emit();
        pending_ = std::move(next);
        return out;
      }
      // `next` goes back before pending_: one of them is wrong.
      if (pending_is_spike(*next, skip)) {
        skip(SkippedRow{path_, pending_->line, "timestamp outlier",
                        std::to_string(pending_->t) + " is beyond the rows around it (next: " +
                            std::to_string(next->t) + ")"});
        pending_ = std::move(next);
      } else {
        skip(SkippedRow{path_, next->line, "timestamp decreases",
                        std::to_string(next->t) + " after " + std::to_string(pending_->t)});
      }
    }
  }

 private:
  /// A parsed row not handed out yet.
  struct Row {
    Sample sample;
    TimestampNs t = 0;
    std::size_t line = 0;
  };

  /// The next parsed row (the pushed-back one first), or nullopt at end of file.
  template <typename SkipFn>
  std::optional<Row> next_row(SkipFn&& skip) {
    if (pushed_back_) return std::exchange(pushed_back_, std::nullopt);
    std::string line;
    while (std::getline(in_, line)) {
      ++line_no_;
      const std::string_view row = text::trim(line);
      if (row.empty() || row.front() == '#') continue;
      // The last line without its newline: cut off while being written (a killed
      // recorder); even when it parses, a number in it may be cut short.
      if (in_.eof()) {
        skip(SkippedRow{path_, line_no_, "truncated row",
                        "the file ends within this line (no newline): '" +
                            std::string(row.substr(0, 40)) + "'"});
        continue;
      }
      std::string reason, detail;
      std::optional<Sample> s = parse(row, reason, detail);
      if (!s) {
        skip(SkippedRow{path_, line_no_, reason, detail});
        continue;
      }
      const TimestampNs t = timestamp_of(*s);
      return Row{std::move(*s), t, line_no_};
    }
    return std::nullopt;
  }

  /// `next` is before pending_: is pending_ the wrong one? Decided by the last row
  /// handed out; for the first row, by the row after `next` (read and pushed back).
  template <typename SkipFn>
  bool pending_is_spike(const Row& next, SkipFn&& skip) {
    if (have_last_) return next.t >= last_t_;
    pushed_back_ = next_row(skip);
    return !pushed_back_ || pushed_back_->t < pending_->t;
  }

  /// Hands out pending_ (the caller replaces it).
  std::optional<Sample> emit() {
    Sample s = std::move(pending_->sample);
    have_last_ = true;
    last_t_ = pending_->t;
    if (auto* frame = std::get_if<CameraFrame>(&s)) frame->sequence = frames_++;
    if (auto* pps = std::get_if<PpsEdge>(&s)) pps->sequence = pps_++;
    return s;
  }

  std::optional<Sample> parse(std::string_view row, std::string& reason, std::string& detail) {
    if (id_ == StreamId::kGnss0) return parse_nmea(row, reason, detail);
    const auto fields = text::split(row, ',');
    std::int64_t t = 0;
    if (!text::parse_int64(fields[0], t) || t < 0) {
      reason = "bad timestamp";
      detail = "'" + std::string(fields[0].substr(0, 40)) + "' is not a nanosecond count";
      return std::nullopt;
    }
    const auto numbers = [&](std::size_t first, std::size_t count, double* out) {
      for (std::size_t i = 0; i < count; ++i) {
        if (!text::parse_double(fields[first + i], out[i])) {
          reason = "not a number";
          detail = "field " + std::to_string(first + i + 1) + " is '" +
                   std::string(fields[first + i].substr(0, 40)) + "'";
          return false;
        }
      }
      return true;
    };
    const auto count = [&](std::size_t lo, std::size_t hi) {
      if (fields.size() >= lo && fields.size() <= hi) return true;
      reason = "wrong number of fields";
      detail = std::to_string(fields.size()) + " fields, expected " + std::to_string(lo) +
               (hi != lo ? " to " + std::to_string(hi) : "");
      return false;
    };
    switch (id_) {
      case StreamId::kImu0: {
        double v[6];
        if (!count(7, 7) || !numbers(1, 6, v)) return std::nullopt;
        return ImuSample{t, {v[0], v[1], v[2]}, {v[3], v[4], v[5]}};
      }
      case StreamId::kMag0: {
        double v[3];
        if (!count(4, 4) || !numbers(1, 3, v)) return std::nullopt;
        return MagSample{t, {v[0], v[1], v[2]}};
      }
      case StreamId::kPps0:
        if (!count(1, 1)) return std::nullopt;
        return PpsEdge{t, 0};  // sequence: set when handed out
      case StreamId::kCam0: {
        if (!count(2, 2)) return std::nullopt;
        if (fields[1].empty() || fields[1].find('/') != std::string_view::npos) {
          reason = "bad file name";
          detail = "'" + std::string(fields[1].substr(0, 40)) + "'";
          return std::nullopt;
        }
        return CameraFrame{t, 0, dir_ / "data" / std::string(fields[1])};
      }
      case StreamId::kGroundTruth: {
        double v[16];
        if (fields.size() < 8) {
          count(8, 17);
          return std::nullopt;
        }
        const std::size_t n = std::min<std::size_t>(fields.size(), 17) - 1;
        if (!numbers(1, n, v)) return std::nullopt;
        GroundTruthState g;
        g.t_ns = t;
        g.p_WB = {v[0], v[1], v[2]};
        const Eigen::Quaterniond q(v[3], v[4], v[5], v[6]);
        if (std::abs(q.norm() - 1.0) > 1e-3) {
          reason = "quaternion not unit";
          detail = "norm " + std::to_string(q.norm());
          return std::nullopt;
        }
        g.q_WB = q.normalized();
        if (n >= 10) g.v_WB = Eigen::Vector3d(v[7], v[8], v[9]);
        if (n >= 13) g.b_g = Eigen::Vector3d(v[10], v[11], v[12]);
        if (n >= 16) g.b_a = Eigen::Vector3d(v[13], v[14], v[15]);
        return g;
      }
      case StreamId::kGnss0:
        break;
    }
    return std::nullopt;
  }

  // "<rx_ns> <sentence>": the sentence is kept byte for byte; judging it is the NMEA
  // parser's job (a corrupt sentence is still a received line).
  std::optional<Sample> parse_nmea(std::string_view row, std::string& reason, std::string& detail) {
    const std::size_t space = row.find(' ');
    std::int64_t t = 0;
    if (space == std::string_view::npos && text::parse_int64(row, t)) {
      reason = "no sentence";
      detail = "timestamp without a sentence";
      return std::nullopt;
    }
    if (space == std::string_view::npos || !text::parse_int64(row.substr(0, space), t) || t < 0) {
      reason = "bad timestamp";
      detail = "line does not start with '<nanoseconds> '";
      return std::nullopt;
    }
    const std::string_view sentence = text::trim(row.substr(space + 1));
    if (sentence.empty()) {
      reason = "no sentence";
      detail = "timestamp without a sentence";
      return std::nullopt;
    }
    return NmeaSentence{t, std::string(sentence)};
  }

  StreamId id_;
  fs::path dir_;
  fs::path path_;
  std::ifstream in_;
  std::size_t line_no_ = 0;
  std::optional<Row> pending_;      // read, in order with the rows before it, not handed out
  std::optional<Row> pushed_back_;  // read ahead to judge the first row, not yet looked at
  bool have_last_ = false;
  TimestampNs last_t_ = 0;  // the last row handed out
  std::uint64_t frames_ = 0;
  std::uint64_t pps_ = 0;
};

SessionReader::SessionReader(SessionLayout layout) : SessionReader(std::move(layout), Options{}) {}

SessionReader::SessionReader(SessionLayout layout, Options options)
    : layout_(std::move(layout)), options_(options) {
  for (StreamId id : layout_.streams) {
    if (id == StreamId::kGroundTruth && !options_.include_ground_truth) continue;
    cursors_.push_back(std::make_unique<StreamCursor>(id, layout_.stream_dir(id)));
  }
  heads_.resize(cursors_.size());
  for (std::size_t i = 0; i < cursors_.size(); ++i) advance(i);
}

SessionReader::~SessionReader() = default;
SessionReader::SessionReader(SessionReader&&) noexcept = default;
SessionReader& SessionReader::operator=(SessionReader&&) noexcept = default;

void SessionReader::record_skip(StreamId id, const SkippedRow& row) {
  StreamStats& st = stats_[static_cast<int>(id)];
  ++st.skipped;
  ++st.skipped_by_reason[row.reason];
  if (skipped_.size() < options_.max_recorded_skips) skipped_.push_back(row);
}

void SessionReader::advance(std::size_t i) {
  StreamCursor& c = *cursors_[i];
  heads_[i] = c.read([&](const SkippedRow& row) { record_skip(c.id(), row); });
}

std::optional<Sample> SessionReader::next() {
  std::size_t best = heads_.size();
  for (std::size_t i = 0; i < heads_.size(); ++i) {
    if (!heads_[i]) continue;
    if (best == heads_.size() || timestamp_of(*heads_[i]) < timestamp_of(*heads_[best])) best = i;
  }
  if (best == heads_.size()) return std::nullopt;
  Sample out = std::move(*heads_[best]);
  StreamStats& st = stats_[static_cast<int>(cursors_[best]->id())];
  const TimestampNs t = timestamp_of(out);
  if (st.samples == 0) st.first_ns = t;
  st.last_ns = t;
  ++st.samples;
  advance(best);
  return out;
}

const StreamStats& SessionReader::stats(StreamId id) const { return stats_[static_cast<int>(id)]; }

std::vector<GroundTruthState> read_ground_truth(const SessionLayout& layout,
                                                std::vector<SkippedRow>* skipped) {
  std::vector<GroundTruthState> out;
  if (!layout.has(StreamId::kGroundTruth)) return out;
  SessionLayout only_truth = layout;
  only_truth.streams = {StreamId::kGroundTruth};
  SessionReader reader(only_truth);
  while (auto s = reader.next()) out.push_back(std::get<GroundTruthState>(*s));
  if (skipped)
    skipped->insert(skipped->end(), reader.skipped_rows().begin(), reader.skipped_rows().end());
  return out;
}

}  // namespace geoposed
