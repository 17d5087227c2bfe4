#pragma once
// V4l2Stream: one open V4L2 capture device, streaming through a small ring of mmap'ed
// buffers. A plain object (no thread, no waiting beyond the poll timeout it is given):
// V4l2Camera reopens it when the device goes away, V4l2CameraDriver gives it a thread.
//
// open(): open(2) the path (a /dev/videoN node or a /dev/v4l/by-id/ symlink, which open
// follows) non-blocking; VIDIOC_QUERYCAP (single-planar capture + streaming I/O, else an
// error saying what the device is); VIDIOC_ENUM_FMT, the configured format or the first
// of GREY, YUYV, MJPEG it offers (none: an error listing what it offers); VIDIOC_S_FMT
// with the configured size (or the current one), read back: another format or size than
// asked is an error naming both; VIDIOC_S_PARM for the frame rate where the driver
// supports V4L2_CAP_TIMEPERFRAME; the exposure (V4L2_CID_EXPOSURE_ABSOLUTE, 100 us units)
// when readable (read again once a second while streaming: auto exposure changes it),
// unless the configuration gives it; VIDIOC_REQBUFS (MMAP, `buffers`), VIDIOC_QUERYBUF + mmap each, VIDIOC_QBUF
// all, VIDIOC_STREAMON. Every failure names the path and the step.
//
// next(): poll(2), VIDIOC_DQBUF, decode (pixel_format.hpp), VIDIOC_QBUF the buffer back.
// Times (TimestampNs, CLOCK_MONOTONIC: the host clock every sample uses):
//   - a buffer flagged V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC keeps the kernel's stamp; other
//     clocks (UNKNOWN, COPY), or a stamp more than 5 s before or 1 s after now, get the
//     dequeue time instead (counted: host_timestamps);
//   - moved to mid-exposure where the exposure time is known: +exposure/2 for a
//     start-of-exposure stamp (V4L2_BUF_FLAG_TSTAMP_SRC_SOE), -exposure/2 for an
//     end-of-frame one (the default, _EOF; the readout time is not known and not removed);
//   - strictly increasing: a frame not after the previous one is dropped (bad_timestamps).
// Sequence numbers (v4l2_buffer.sequence) that skip count the frames the kernel dropped;
// a buffer flagged V4L2_BUF_FLAG_ERROR or that does not decode is dropped (bad_frames).
// ENODEV/EIO from an ioctl, POLLERR/POLLHUP/POLLNVAL: the device is lost (the caller
// closes and reopens it). EAGAIN is normal (nothing ready) and counted.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include "geoposed/core/time.hpp"
#include "geoposed/drivers/v4l2/pixel_format.hpp"
#include "geoposed/drivers/v4l2/syscalls.hpp"

namespace geoposed::drivers {

/// What to open and ask for. Zero / empty: what the device has.
struct V4l2StreamConfig {
  std::string path;                   ///< /dev/video0 or /dev/v4l/by-id/...
  std::optional<PixelFormat> format;  ///< none: GREY, YUYV, MJPEG, the first offered
  int width = 0, height = 0;          ///< both or neither
  double rate_hz = 0;
  unsigned buffers = 4;                    ///< the mmap ring (the driver may give more or fewer)
  std::optional<double> exposure_s;        ///< overrides V4L2_CID_EXPOSURE_ABSOLUTE
  /// false: frames are checked (check_frame) and timed but not decoded, and delivered with
  /// an empty image, for a consumer that needs only their times (the live service until
  /// SLAM runs live: an MJPEG decode costs ~0.9 ms a 640x480 frame).
  bool decode = true;
};

/// One delivered frame.
struct CameraCapture {
  TimestampNs t_ns = 0;          ///< mid-exposure where known, CLOCK_MONOTONIC
  std::uint32_t device_sequence = 0;  ///< v4l2_buffer.sequence (restarts at each open)
  cv::Mat image;                 ///< CV_8UC1, its own memory; empty when not decoding
};

/// Counters of one stream (V4l2Camera adds them up over reopens).
struct V4l2StreamStats {
  std::uint64_t frames = 0;           ///< delivered
  std::uint64_t dropped = 0;          ///< skipped sequence numbers (dropped by the kernel/device)
  std::uint64_t bad_frames = 0;       ///< V4L2_BUF_FLAG_ERROR, short or undecodable buffers
  std::uint64_t bad_timestamps = 0;   ///< frames whose time did not increase (dropped)
  std::uint64_t host_timestamps = 0;  ///< frames timed at dequeue (no usable kernel stamp)
  std::uint64_t eagain = 0;           ///< DQBUF found nothing (EAGAIN)
};

/// What S_FMT/S_PARM settled on, for the log and status.
struct V4l2StreamInfo {
  std::string driver, card, bus_info;
  FrameLayout layout;
  double rate_hz = 0;                ///< 0: unknown
  std::optional<double> exposure_s;  ///< used for mid-exposure
  unsigned buffers = 0;
  std::string describe() const;      ///< "uvcvideo 'HD Camera', 640x480 MJPG @ 30 Hz, 4 buffers"
};

class V4l2Stream {
 public:
  V4l2Stream(V4l2Syscalls& sys, V4l2StreamConfig config);
  ~V4l2Stream();  ///< close()
  V4l2Stream(const V4l2Stream&) = delete;
  V4l2Stream& operator=(const V4l2Stream&) = delete;

  /// Opens, negotiates and starts streaming. False with `error` set on failure (closed).
  bool open(std::string& error);
  /// STREAMOFF, unmaps, frees the buffers, closes; errors ignored (the device may be gone).
  void close();
  bool is_open() const { return fd_ >= 0; }
  const V4l2StreamInfo& info() const { return info_; }

  enum class Next { kFrame, kNothing, kLost };
  /// Waits up to `timeout_ms` for a frame. kFrame: `out` is set; kNothing: timeout,
  /// EAGAIN, or a frame dropped (counted); kLost: the device is gone (`error` says why).
  /// `now` reads CLOCK_MONOTONIC (after the wait: host timestamps, plausibility).
  Next next(int timeout_ms, const std::function<TimestampNs()>& now, CameraCapture& out,
            std::string& error);

  const V4l2StreamStats& stats() const { return stats_; }
  /// Why the last bad frame was dropped (for the log).
  const std::string& last_bad_frame() const { return last_bad_frame_; }
  /// The time of the last delivered frame (carried over a reopen by V4l2Camera so that
  /// times stay increasing).
  std::optional<TimestampNs> last_time() const { return last_t_; }
  void set_last_time(std::optional<TimestampNs> t) { last_t_ = t; }

 private:
  struct Mapping {
    void* addr = nullptr;
    std::size_t length = 0;
  };
  bool fail(std::string& error, const std::string& what);
  bool xioctl(unsigned long request, void* arg, const char* name, std::string& error);
  void read_exposure();  // V4L2_CID_EXPOSURE_ABSOLUTE into info_.exposure_s

  V4l2Syscalls& sys_;
  V4l2StreamConfig config_;
  int fd_ = -1;
  bool streaming_ = false;
  std::vector<Mapping> buffers_;
  V4l2StreamInfo info_;
  V4l2StreamStats stats_;
  std::optional<std::uint32_t> last_sequence_;
  std::optional<TimestampNs> last_t_;
  std::string last_bad_frame_;
  std::optional<TimestampNs> exposure_read_ns_;
};

}  // namespace geoposed::drivers
