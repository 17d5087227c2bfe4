// Fuzz harness: what a client writes to the pose socket, through the server's side of
// the framing (proto::FrameDecoder with the publisher's 64 KiB client bound) and the
// Envelope parser.
//
// Input layout: byte 0 chooses the read size (a socket delivers any split); the rest is
// the byte stream. Invariants: the decoder never buffers more than the frame bound plus
// one read beyond what it has consumed; once failed it stays failed; every decoded
// envelope survives a serialise/parse round trip unchanged.

#include <string>
#include <string_view>

#include "fuzz_target.hpp"
#include "geoposed/proto/framing.hpp"

using geoposed::proto::FrameDecoder;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  constexpr std::uint32_t kClientBound = 64 * 1024;  // pose_protocol.hpp kMaxClientFrameBytes
  const std::size_t chunk = 1 + data[0];
  const std::string_view bytes(reinterpret_cast<const char*>(data + 1), size - 1);

  FrameDecoder decoder(kClientBound);
  geoposed::v1::Envelope e, again;
  bool failed = false;
  for (std::size_t at = 0; at < bytes.size() && !failed; at += chunk) {
    decoder.feed(bytes.substr(at, chunk));
    for (;;) {
      const FrameDecoder::Result r = decoder.next(e);
      if (r == FrameDecoder::Result::kNeedMore) break;
      if (r == FrameDecoder::Result::kError) {
        FUZZ_CHECK(!decoder.error().empty());
        FUZZ_CHECK(decoder.next(e) == FrameDecoder::Result::kError);  // stays failed
        failed = true;
        break;
      }
      const std::string wire = e.SerializeAsString();
      FUZZ_CHECK(again.ParseFromString(wire));
      FUZZ_CHECK(again.SerializeAsString() == wire);
    }
    if (!failed) FUZZ_CHECK(decoder.buffered() <= geoposed::proto::kFrameHeaderBytes + kClientBound + chunk);
  }
  return 0;
}
