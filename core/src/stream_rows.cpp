#include "geoposed/core/stream_rows.hpp"

#include <algorithm>
#include <istream>
#include <utility>

#include "text.hpp"

namespace geoposed {

StreamRows::StreamRows(StreamId id, std::filesystem::path dir, std::filesystem::path file,
                       std::istream& in)
    : id_(id), dir_(std::move(dir)), path_(std::move(file)), in_(in) {}

std::optional<Sample> StreamRows::read(const SkipFn& skip) {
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
                      std::to_string(pending_->t) +
                          " is beyond the rows around it (next: " + std::to_string(next->t) + ")"});
      pending_ = std::move(next);
    } else {
      skip(SkippedRow{path_, next->line, "timestamp decreases",
                      std::to_string(next->t) + " after " + std::to_string(pending_->t)});
    }
  }
}

/// The next parsed row (the pushed-back one first), or nullopt at the end of the input.
std::optional<StreamRows::Row> StreamRows::next_row(const SkipFn& skip) {
  if (pushed_back_) return std::exchange(pushed_back_, std::nullopt);
  while (std::getline(in_, line_)) {
    ++line_no_;
    const std::string_view row = text::trim(line_);
    if (row.empty() || row.front() == '#') continue;
    // The last line without its newline: cut off while being written (a killed
    // recorder); even when it parses, a number in it may be cut short.
    if (in_.eof()) {
      skip(SkippedRow{
          path_, line_no_, "truncated row",
          "the file ends within this line (no newline): '" + std::string(row.substr(0, 40)) + "'"});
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
bool StreamRows::pending_is_spike(const Row& next, const SkipFn& skip) {
  if (have_last_) return next.t >= last_t_;
  pushed_back_ = next_row(skip);
  return !pushed_back_ || pushed_back_->t < pending_->t;
}

/// Hands out pending_ (the caller replaces it).
std::optional<Sample> StreamRows::emit() {
  Sample s = std::move(pending_->sample);
  have_last_ = true;
  last_t_ = pending_->t;
  if (auto* frame = std::get_if<CameraFrame>(&s)) frame->sequence = frames_++;
  if (auto* pps = std::get_if<PpsEdge>(&s)) pps->sequence = pps_++;
  return s;
}

std::optional<Sample> StreamRows::parse(std::string_view row, std::string& reason,
                                        std::string& detail) const {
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
std::optional<Sample> StreamRows::parse_nmea(std::string_view row, std::string& reason,
                                             std::string& detail) const {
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

}  // namespace geoposed
