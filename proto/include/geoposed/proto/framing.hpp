#pragma once
// Framing of the geoposed.v1 protocol on a stream socket: every frame is a 4-byte
// little-endian unsigned payload length N followed by N bytes, one serialized
// geoposed.v1.Envelope. N is at most kMaxFrameBytes; a peer that announces more is
// broken and gets disconnected.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "geoposed/v1/geoposed.pb.h"

namespace geoposed::proto {

inline constexpr std::uint32_t kProtocolMajor = 1;
inline constexpr std::uint32_t kProtocolMinor = 2;  ///< 1: Status.mag_calibration, .slam; Pose.validity, .v_covariance; 2: RecordRequest/RecordReply, Status.recording
inline constexpr std::size_t kFrameHeaderBytes = 4;
/// Largest payload either side may send (1 MiB).
inline constexpr std::uint32_t kMaxFrameBytes = 1u << 20;

/// The whole frame (header + payload) for one envelope.
std::string encode_frame(const v1::Envelope& envelope);

/// Splits a byte stream into envelopes. Feed it what the socket gave; take envelopes
/// out with next(). Invariant: once it has failed it stays failed (the stream has no
/// resynchronisation point, so the connection must be closed).
class FrameDecoder {
 public:
  enum class Result { kNeedMore, kFrame, kError };

  explicit FrameDecoder(std::uint32_t max_frame_bytes = kMaxFrameBytes)
      : max_frame_bytes_(max_frame_bytes) {}

  void feed(const char* data, std::size_t size) { buffer_.append(data, size); }
  void feed(std::string_view data) { buffer_.append(data); }

  /// kFrame: `out` holds the next envelope. kNeedMore: feed more bytes. kError: the
  /// stream is broken (oversized or unparseable frame); error() says why.
  Result next(v1::Envelope& out);

  const std::string& error() const { return error_; }
  std::size_t buffered() const { return buffer_.size() - consumed_; }

 private:
  std::uint32_t max_frame_bytes_;
  std::string buffer_;
  std::size_t consumed_ = 0;
  std::string error_;
};

}  // namespace geoposed::proto
