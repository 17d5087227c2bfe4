#include "geoposed/core/session_reader.hpp"

#include <utility>

#include "geoposed/core/error.hpp"

namespace geoposed {
namespace fs = std::filesystem;

double StreamStats::mean_rate_hz() const {
  if (samples < 2 || last_ns <= first_ns) return 0.0;
  return static_cast<double>(samples - 1) / to_seconds(last_ns - first_ns);
}

/// One stream's data file, open, and its rows.
class SessionReader::StreamCursor {
 public:
  StreamCursor(StreamId id, const fs::path& dir)
      : in_(dir / data_file_name(id)), rows_(id, dir, dir / data_file_name(id), in_) {
    if (!in_) throw InputError(rows_.path(), "cannot open");
  }
  StreamId id() const { return rows_.id(); }
  std::optional<Sample> read(const StreamRows::SkipFn& skip) { return rows_.read(skip); }

 private:
  std::ifstream in_;
  StreamRows rows_;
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
