#pragma once
// GpsdProtocol: the gpsd client protocol (gpsd 3.22, proto_major 3) on the
// gpsd-compatible endpoint: a session per client that answers its commands
// (gpsd_requests.hpp: ?WATCH, ?POLL, ?DEVICES, ?DEVICE, ?VERSION; anything else an
// ERROR) and the fan-out of the fused state to the watching clients (TPV + ATT, with
// "geoposed":true GEOPOSE, or NMEA; SKY on each fix; gpsd_reports.hpp formats them).
//
// Invariants: a client gets VERSION on connect; reports go only to clients with ?WATCH
// enabled, each at most once per 1/rate_hz of pose time; a request line over
// kMaxGpsdRequestBytes disconnects the client (counted as an error). Loop thread only,
// except watching(), which any thread may read. Knows nothing of sockets: it speaks
// through each client's Link.

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "geoposed/core/gnss_fix.hpp"
#include "geoposed/service/gpsd_reports.hpp"
#include "geoposed/service/protocol.hpp"

namespace geoposed::service {

class GpsdProtocol final : public Protocol {
 public:
  GpsdProtocol(std::string software_version, double rate_hz);
  ~GpsdProtocol() override;

  std::unique_ptr<Session> open(Link& link) override;
  Frame last_words(const std::string& reason) const override;
  std::string activity() const override { return "?WATCH"; }

  /// The latest fused body pose: TPV and ATT (GEOPOSE, NMEA) to the watching clients
  /// due for one (by pose time); kept for ?POLL.
  void publish(const FusedState& state);
  /// A receiver fix: SKY to the clients watching JSON; kept for ?POLL.
  void publish(const GnssFix& fix);
  /// The report rate bound [Hz] (<= 0: none).
  void set_rate_hz(double rate_hz) { rate_hz_ = rate_hz; }

  /// Clients with ?WATCH enabled now (any thread).
  std::uint32_t watching() const { return watching_.load(std::memory_order_relaxed); }

 private:
  class GpsdSession;
  friend class GpsdSession;

  std::string software_version_;
  double rate_hz_;
  std::vector<GpsdSession*> sessions_;  // the open ones, in connection order
  std::optional<FusedState> fused_;
  std::optional<GnssFix> last_fix_;
  std::atomic<std::uint32_t> watching_{0};
};

}  // namespace geoposed::service
