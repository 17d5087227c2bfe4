#pragma once
// Bounded history for out-of-order measurements: a fixed-capacity ring of IMU samples,
// each with the filter state at its time (after every measurement up to that time).
// No allocation after construction.

#include <optional>
#include <cassert>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "geoposed/core/samples.hpp"
#include "geoposed/fusion/state.hpp"

namespace geoposed::fusion {

/// Fixed-capacity ring buffer; pushing onto a full ring drops the oldest element.
template <typename T>
class RingBuffer {
 public:
  explicit RingBuffer(std::size_t capacity) : data_(capacity > 0 ? capacity : 1) {}
  std::size_t size() const { return size_; }
  std::size_t capacity() const { return data_.size(); }
  bool empty() const { return size_ == 0; }
  void clear() { head_ = size_ = 0; }
  /// i = 0 is the oldest element.
  T& operator[](std::size_t i) { return data_[(head_ + i) % data_.size()]; }
  const T& operator[](std::size_t i) const { return data_[(head_ + i) % data_.size()]; }
  T& back() { return (*this)[size_ - 1]; }
  const T& back() const { return (*this)[size_ - 1]; }
  const T& front() const { return (*this)[0]; }
  /// Appends a slot (overwriting the oldest when full) and returns it for filling.
  T& push_slot() {
    if (size_ == data_.size()) {
      head_ = (head_ + 1) % data_.size();
    } else {
      ++size_;
    }
    return back();
  }

 private:
  std::vector<T> data_;
  std::size_t head_ = 0, size_ = 0;
};

/// Filter bookkeeping that evolves with the measurements and so must be restored when
/// re-processing from an older state.
struct FilterAux {
  int gnss_consecutive_rejections = 0;
  std::optional<TimestampNs> last_gnss_t_ns;  ///< the previous GNSS position applied
  /// An unaligned start (InitializerConfig::start_unaligned): the yaw error is held out
  /// of every update but the magnetometer heading's (a Schmidt "consider" state: its
  /// covariance is propagated and used, its value not corrected), until the alignment
  /// (the GSF's yaw, or the heading bringing its sigma below gsf_max_sigma_rad).
  bool yaw_held = false;

  std::optional<TimestampNs> last_gnss_height_t_ns;  ///< ... the previous 3D one (c_U's time)

  /// Magnetometer heading updates accepted in a row (a gated, disturbed or failed one
  /// sets it to 0; so does a yaw reset): the yaw reset's "an absolute heading confirms
  /// the filter" (YawResetTuning::heading_confirms_streak).
  int mag_heading_streak = 0;
};

/// The latest outcome of one measurement's update (kept so that re-processing a
/// measurement replaces its count instead of adding to it).
enum class Outcome : std::uint8_t { kNone, kAccepted, kGated, kNumerics, kForced, kPrecheck };

/// One IMU sample and the filter state at its time.
struct HistoryEntry {
  ImuSample imu;
  FilterState state;  ///< state.x.t_ns == imu.t_ns
  FilterAux aux;
  bool zupt = false;  ///< apply a zero-velocity (and zero-rate) update at this sample
  Outcome zupt_outcome = Outcome::kNone, zero_rate_outcome = Outcome::kNone;
};

}  // namespace geoposed::fusion
