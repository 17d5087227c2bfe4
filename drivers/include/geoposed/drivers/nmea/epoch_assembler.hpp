#pragma once
// EpochAssembler: NMEA sentences (text + receive time) and PPS edges in, GnssFix out.
//
// The one deterministic path from receiver output to fixes, used by the live driver,
// `geoposed gnss decode` and replay alike, so all three give the same fixes.
//
// Epoch rule. An epoch is the group of sentences of one UTC time of day. Sentences that
// carry a time (GGA, RMC, GNS, GST, ZDA) name the epoch; sentences without one (GSA, GSV,
// VTG, HDT) join the epoch in progress, or, before any timed sentence, the epoch that
// the next timed sentence names. The epoch in progress is complete
//  * when a timed sentence with a different time of day arrives (the common case; the
//    fix then comes out one sentence into the next epoch), or
//  * right after the configured `end_of_epoch` sentence type (lower latency when the
//    receiver's last sentence per epoch is known, e.g. GGA on many u-blox set-ups), or
//  * on tick(now) when no sentence has arrived for `idle_complete_ns` (the pipeline ticks
//    with every sample's host time, so in replay this too is deterministic), or
//  * on flush() (end of input).
// A timed sentence that names the epoch completed last (it arrived after the configured
// end-of-epoch sentence) is dropped and counted as late.
//
// Date. RMC (valid or void) and ZDA carry the date; in epochs without either the date
// follows from the last one seen, advanced by a day when the time of day wraps past
// midnight. A void RMC without a time dates the epoch it joins while no date is known. Old
// receivers with the GPS week-number rollover bug report dates 1024 weeks early:
// with `week_rollover_floor` set, dates before it are moved forward by 1024 weeks.
//
// Held altitude. Some receivers skip GGA in some epochs (RMC only): an epoch with a
// position and no altitude at most 2.5 s after a 3D epoch (two missed GGAs at 1 Hz) is 3D
// with that epoch's altitude, marked `altitude_held` (gpsd keeps such epochs 3D too). A 3D
// fix always has a height: without an altitude of its own or a held one, an epoch is 2D
// whatever GSA says.
//
// The rest of the fix (mode, quality, covariance, host time) is documented in docs/gnss.md.

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "geoposed/core/gnss_fix.hpp"
#include "geoposed/core/samples.hpp"
#include "geoposed/drivers/clock_model.hpp"
#include "geoposed/drivers/gnss_covariance.hpp"
#include "geoposed/drivers/nmea/parser.hpp"

namespace geoposed::drivers::nmea {

/// How long after its last sentence the pipeline (replay, run, record, export) completes
/// an epoch: 100 ms, rather than when the next epoch begins (up to a whole GNSS period
/// later). One value, so that every consumer of a session makes the same fixes.
inline constexpr DurationNs kPipelineIdleCompleteNs = 100'000'000;

struct EpochAssemblerConfig {
  ParserConfig parser;
  std::optional<SentenceType> end_of_epoch;
  /// With tick(): complete an epoch this long after its last sentence. Empty: never
  /// (the epoch then ends only with the next epoch's first timed sentence).
  std::optional<DurationNs> idle_complete_ns;
  std::optional<UtcDate> week_rollover_floor;
  /// A 3D fix whose receiver sent an MSL altitude but no geoid separation gets the
  /// separation of the EGM96 model (geoid.hpp), marked `geoid_separation_modelled`, and
  /// so an ellipsoidal height. Off: such fixes have no height (`height_known` false).
  bool geoid_model = true;
  UereTable uere;
  ClockModelConfig clock;
};

struct EpochStats {
  std::uint64_t epochs = 0;               ///< fixes emitted
  std::uint64_t late_sentences = 0;       ///< timed sentences of an already completed epoch
  std::uint64_t untimed_discarded = 0;    ///< untimed sentences left over at flush()
  std::uint64_t week_rollover_fixed = 0;  ///< dates moved forward by 1024 weeks
};

class EpochAssembler {
 public:
  explicit EpochAssembler(EpochAssemblerConfig config = {});

  /// Parses one sentence; appends the fix of an epoch this completes to `out`.
  /// Returns how the line parsed (status, error, field; the decoded sentence is not kept).
  ParseResult add_sentence(const NmeaSentence& sentence, std::vector<GnssFix>& out) {
    return add_line(sentence.text, sentence.rx_ns, out);
  }
  /// The same for a line that is not (yet) an NmeaSentence.
  ParseResult add_line(std::string_view text, TimestampNs rx_ns, std::vector<GnssFix>& out);
  /// Records a PPS edge for the clock model.
  void add_pps(const PpsEdge& edge);
  /// Host time `now` has come: completes the epoch in progress if it has a time and its
  /// last sentence is older than config.idle_complete_ns.
  void tick(TimestampNs now, std::vector<GnssFix>& out);
  /// Completes the epoch in progress, if it has a time (end of input).
  void flush(std::vector<GnssFix>& out);

  const ParserStats& parser_stats() const { return parser_.stats(); }
  const EpochStats& stats() const { return stats_; }
  const EpochAssemblerConfig& config() const { return config_; }

 private:
  struct Epoch {
    std::optional<std::int64_t> tod_ns;
    TimestampNs first_rx = 0, last_rx = 0;
    bool any = false;
    std::optional<Gga> gga;
    std::optional<Gns> gns;
    std::optional<Rmc> rmc;
    std::optional<Gst> gst;
    std::optional<Vtg> vtg;
    std::optional<Zda> zda;
    std::optional<Hdt> hdt;
    int gsa_fix_type = 0;
    std::optional<double> pdop, hdop, vdop;
    std::vector<std::pair<int, int>> used;  // (system id or 0, prn)
    std::vector<GnssSatellite> sky;
  };

  void add_decoded(const Sentence& s, TimestampNs rx_ns, std::vector<GnssFix>& out);
  void complete(std::vector<GnssFix>& out);
  GnssFix build(Epoch& e);

  EpochAssemblerConfig config_;
  NmeaParser parser_;
  ClockModel clock_;
  EpochStats stats_;
  Epoch epoch_;
  std::optional<std::int64_t> last_completed_tod_;
  // Date tracking: the date of the last completed epoch and its time of day.
  std::optional<std::int64_t> last_day_;  // days since 1970-01-01
  std::int64_t last_tod_ = 0;
  std::int64_t continuous_day_ = 0;  // day counter used while no date is known
  // The last 3D epoch's own MSL altitude and sent geoid separation (docs/gnss.md, "held
  // altitude"): for the next epoch when it has a position but no altitude.
  std::optional<double> held_alt_, held_sep_;
  std::int64_t held_tod_ = 0;
};

/// Days since 1970-01-01 of a UTC date (std::chrono's proleptic Gregorian calendar;
/// out-of-range days of a month roll over as sys_days does).
std::int64_t days_since_epoch(const UtcDate& date);

}  // namespace geoposed::drivers::nmea
