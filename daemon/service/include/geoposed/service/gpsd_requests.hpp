#pragma once
// The gpsd client protocol's requests, parsed without sockets or state: what a client
// of the gpsd-compatible endpoint sends ("?WATCH={...};", "?POLL;", ...) split into
// commands, each parsed into a GpsdCommand, and the replies that depend on nothing but
// the request (WATCH, ERROR). Pure functions and types: fuzzed on their own
// (tests/fuzz/gpsd_fuzz.cpp) and unit-tested; gpsd_protocol.hpp serves them.
//
// Invariants: any byte string is accepted (nothing throws); every reply is one line
// of valid JSON (client bytes quoted in an ERROR are UTF-8-sanitised: invalid UTF-8
// becomes U+FFFD); a request line longer than kMaxGpsdRequestBytes is an error that
// stays (the client is disconnected).

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace geoposed::service {

/// Longest pending request line [bytes].
inline constexpr std::size_t kMaxGpsdRequestBytes = 8192;

/// Splits a client's byte stream (any split) into commands: separated by ';' or '\n',
/// leading blanks, CRs and empty commands skipped, trailing CRs and spaces removed.
/// Linear time in the bytes fed, however they are split.
class GpsdRequestSplitter {
 public:
  enum class Result { kCommand, kNeedMore, kTooLong };
  void feed(std::string_view bytes) { buffer_.append(bytes); }
  /// The next complete command into `command`; kTooLong once more than
  /// kMaxGpsdRequestBytes are pending without a separator (and from then on).
  Result next(std::string& command);
  std::size_t buffered() const { return buffer_.size(); }

 private:
  std::string buffer_;
  std::size_t scanned_ = 0;  ///< bytes of buffer_ known to hold no separator
  bool failed_ = false;
};

/// One parsed command.
struct GpsdCommand {
  enum class Verb { kVersion, kDevices, kDevice, kWatch, kPoll, kInvalid };
  Verb verb = Verb::kInvalid;
  /// ?WATCH: whether "=..." followed, and the flags it names (value: gpsd's reading,
  /// true for true or a non-zero number, false for anything else).
  bool watch_object = false;
  std::optional<bool> enable, json, nmea, raw, geoposed;
  /// kInvalid: the ERROR message ("Unrecognized request '...'", "Invalid WATCH: ...").
  std::string error;
};

GpsdCommand parse_gpsd_command(std::string_view command);

/// A client's ?WATCH state.
struct GpsdWatch {
  bool enable = false;  ///< watching: reports are streamed
  bool json = false;    ///< TPV/ATT/SKY objects
  bool nmea = false;    ///< NMEA sentences (also "raw": our raw data is NMEA)
  bool ext = false;     ///< "geoposed":true: class GEOPOSE objects too
};

/// `w` after the ?WATCH `c` (kWatch with an object), as gpsd applies it: the named
/// flags set, "raw" means NMEA, enabling without naming a format means JSON.
GpsdWatch apply_watch(GpsdWatch w, const GpsdCommand& c);

/// {"class":"WATCH",...} for the state `w`.
std::string gpsd_watch_json(const GpsdWatch& w);
/// {"class":"ERROR","message":...}, invalid UTF-8 in `message` replaced by U+FFFD.
std::string gpsd_error_json(const std::string& message);

}  // namespace geoposed::service
