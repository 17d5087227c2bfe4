#pragma once
// FakeV4l2: a V4L2 capture device behind the V4l2Syscalls layer, on its own fake
// CLOCK_MONOTONIC, for the camera driver's tests (no kernel, no sleeps).
//
// The device exposes a frame every `period_ns` while streaming: at poll() the next frame
// is due at `next_frame_ns`; if it is due within the poll timeout the clock jumps to it,
// a queued buffer is filled (image, sequence, timestamp, flags) and POLLIN is returned;
// otherwise the clock advances by the timeout and poll returns 0. A frame that finds no
// queued buffer is lost (its sequence number is skipped), as in the kernel. Scripted
// faults: EAGAIN from DQBUF after a ready poll, a skipped sequence number, a flagged
// (V4L2_BUF_FLAG_ERROR) or truncated buffer, an unplug (every call on the old fd fails with
// ENODEV, poll says POLLERR|POLLHUP, open fails with ENOENT) and a replug at a clock time
// (sequence numbers restart at 0), formats and sizes the driver does not honour.

#include <linux/videodev2.h>

#include <cerrno>
#include <cstring>
#include <deque>
#include <functional>
#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <vector>

#include "geoposed/core/time.hpp"
#include "geoposed/drivers/v4l2/syscalls.hpp"

namespace geoposed::drivers::testing {

class FakeV4l2 : public V4l2Syscalls {
 public:
  // --- the device ---
  std::string path = "/dev/video0";
  std::vector<std::uint32_t> formats = {V4L2_PIX_FMT_GREY};
  std::optional<std::uint32_t> forced_format;  ///< S_FMT answers with this instead
  int width = 64, height = 48;
  bool fixed_size = false;  ///< S_FMT keeps width x height whatever is asked
  std::uint32_t caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
  std::uint32_t timestamp_flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_SOE;
  std::optional<int> exposure_100us;  ///< V4L2_CID_EXPOSURE_ABSOLUTE, none: EINVAL
  unsigned max_buffers = 4;
  DurationNs period_ns = 33'333'333;
  TimestampNs now_ns = 1'000 * kNanosecondsPerSecond;  ///< the fake CLOCK_MONOTONIC
  TimestampNs next_frame_ns = now_ns + period_ns;

  /// Per exposed frame (0-based over the device's life): scripted faults.
  std::set<std::uint64_t> skip_frames;     ///< never delivered: a sequence gap
  std::set<std::uint64_t> eagain_frames;   ///< DQBUF returns EAGAIN once before it
  std::set<std::uint64_t> error_frames;    ///< delivered with V4L2_BUF_FLAG_ERROR
  std::set<std::uint64_t> short_frames;    ///< delivered with bytesused = 10
  std::map<std::uint64_t, DurationNs> stamp_offset;  ///< a wrong kernel stamp: this far off
  std::optional<std::uint64_t> unplug_at;  ///< unplugged when this frame is due
  DurationNs replug_after_ns = kNanosecondsPerSecond;

  // --- what happened ---
  std::uint64_t exposed = 0;  ///< frames the device produced (incl. skipped)
  std::uint64_t opens = 0, failed_opens = 0, closes = 0, munmaps = 0, streamons = 0;
  std::optional<TimestampNs> unplugged_ns, replugged_ns;
  /// The pixel value of frame k (GREY/YUYV: every pixel; MJPEG: a flat image).
  static std::uint8_t value_of(std::uint64_t k) { return static_cast<std::uint8_t>((k * 7) & 0xff); }
  std::map<std::uint64_t, TimestampNs> stamp_of;  ///< kernel stamp of each delivered frame

  TimestampNs clock() const { return now_ns; }

  int open(const char* p, int) override {
    maybe_replug();
    if (p != path || !present_) {
      ++failed_opens;
      return -ENOENT;
    }
    if (fd_ >= 0) return -EBUSY;
    ++opens;
    fd_ = next_fd_++;
    sequence_ = 0;
    streaming_ = false;
    buffers_.clear();
    queued_.clear();
    done_.clear();
    return fd_;
  }
  int close(int fd) override {
    ++closes;
    if (fd == fd_) fd_ = -1;
    return 0;
  }
  int mmap(std::size_t length, int fd, off_t offset, void** addr) override {
    if (!live(fd)) return -ENODEV;
    const auto i = static_cast<std::size_t>(offset / kOffsetStep);
    if (i >= buffers_.size() || length != buffers_[i].size()) return -EINVAL;
    *addr = buffers_[i].data();
    return 0;
  }
  int munmap(void*, std::size_t) override {
    ++munmaps;
    return 0;
  }

  int poll(pollfd* fds, nfds_t, int timeout_ms) override {
    pollfd& p = fds[0];
    p.revents = 0;
    if (!live(p.fd)) {
      now_ns += 1'000'000;
      p.revents = POLLERR | POLLHUP;
      return 1;
    }
    if (!done_.empty()) {
      p.revents = POLLIN;
      return 1;
    }
    const TimestampNs until = now_ns + static_cast<DurationNs>(timeout_ms) * 1'000'000;
    while (streaming_ && next_frame_ns <= until) {
      now_ns = std::max(now_ns, next_frame_ns);
      if (unplug_at && exposed == *unplug_at) {
        unplug();
        p.revents = POLLERR | POLLHUP;
        return 1;
      }
      expose();
      if (!done_.empty()) {
        p.revents = POLLIN;
        return 1;
      }
    }
    now_ns = std::max(now_ns, until);
    return 0;
  }

  int ioctl(int fd, unsigned long request, void* arg) override {
    if (!live(fd)) return -ENODEV;
    switch (request) {
      case VIDIOC_QUERYCAP: {
        auto* c = static_cast<v4l2_capability*>(arg);
        std::strcpy(reinterpret_cast<char*>(c->driver), "fake");
        std::strcpy(reinterpret_cast<char*>(c->card), "Fake Camera");
        c->capabilities = caps | V4L2_CAP_DEVICE_CAPS;
        c->device_caps = caps;
        return 0;
      }
      case VIDIOC_ENUM_FMT: {
        auto* d = static_cast<v4l2_fmtdesc*>(arg);
        if (d->index >= formats.size()) return -EINVAL;
        d->pixelformat = formats[d->index];
        return 0;
      }
      case VIDIOC_G_FMT:
      case VIDIOC_S_FMT: {
        auto* f = static_cast<v4l2_format*>(arg);
        if (request == VIDIOC_S_FMT) {
          if (streaming_) return -EBUSY;
          format_ = forced_format ? *forced_format : f->fmt.pix.pixelformat;
          if (!fixed_size) {
            width = static_cast<int>(f->fmt.pix.width);
            height = static_cast<int>(f->fmt.pix.height);
          }
        }
        f->fmt.pix.width = static_cast<__u32>(width);
        f->fmt.pix.height = static_cast<__u32>(height);
        f->fmt.pix.pixelformat = format_;
        f->fmt.pix.bytesperline = format_ == V4L2_PIX_FMT_YUYV ? 2 * width + 8
                                  : format_ == V4L2_PIX_FMT_GREY ? width + 4 : 0;
        f->fmt.pix.sizeimage = image_bytes();
        return 0;
      }
      case VIDIOC_G_PARM:
      case VIDIOC_S_PARM: {
        auto* s = static_cast<v4l2_streamparm*>(arg);
        if (request == VIDIOC_S_PARM) {
          const auto& t = s->parm.capture.timeperframe;
          if (t.denominator == 0) return -EINVAL;
          period_ns = static_cast<DurationNs>(1e9 * t.numerator / t.denominator);
        }
        s->parm.capture.capability = V4L2_CAP_TIMEPERFRAME;
        s->parm.capture.timeperframe.numerator = 1000;
        s->parm.capture.timeperframe.denominator =
            static_cast<__u32>(std::llround(1e12 / static_cast<double>(period_ns)));
        return 0;
      }
      case VIDIOC_G_CTRL: {
        auto* c = static_cast<v4l2_control*>(arg);
        if (c->id != V4L2_CID_EXPOSURE_ABSOLUTE || !exposure_100us) return -EINVAL;
        c->value = *exposure_100us;
        return 0;
      }
      case VIDIOC_REQBUFS: {
        auto* r = static_cast<v4l2_requestbuffers*>(arg);
        if (r->memory != V4L2_MEMORY_MMAP) return -EINVAL;
        if (streaming_) return -EBUSY;
        r->count = std::min(r->count, max_buffers);
        buffers_.assign(r->count, std::vector<std::uint8_t>(std::max<std::size_t>(image_bytes(), 1)));
        queued_.clear();
        done_.clear();
        return 0;
      }
      case VIDIOC_QUERYBUF: {
        auto* b = static_cast<v4l2_buffer*>(arg);
        if (b->index >= buffers_.size()) return -EINVAL;
        b->length = static_cast<__u32>(buffers_[b->index].size());
        b->m.offset = static_cast<__u32>(b->index * kOffsetStep);
        return 0;
      }
      case VIDIOC_QBUF: {
        auto* b = static_cast<v4l2_buffer*>(arg);
        if (b->index >= buffers_.size()) return -EINVAL;
        queued_.push_back(b->index);
        return 0;
      }
      case VIDIOC_DQBUF: {
        auto* b = static_cast<v4l2_buffer*>(arg);
        if (pending_eagain_) {
          pending_eagain_ = false;
          return -EAGAIN;
        }
        if (done_.empty()) return -EAGAIN;
        *b = done_.front();
        done_.pop_front();
        return 0;
      }
      case VIDIOC_STREAMON:
        streaming_ = true;
        ++streamons;
        next_frame_ns = std::max(next_frame_ns, now_ns + period_ns);
        return 0;
      case VIDIOC_STREAMOFF:
        streaming_ = false;
        return 0;
      default:
        return -ENOTTY;
    }
  }

  void unplug() {
    present_ = false;
    fd_ = -1;  // the old descriptor is dead
    streaming_ = false;
    unplugged_ns = now_ns;
    unplug_at.reset();
  }

 private:
  static constexpr off_t kOffsetStep = 1 << 24;

  bool live(int fd) {
    maybe_replug();
    return present_ && fd >= 0 && fd == fd_;
  }
  void maybe_replug() {
    if (!present_ && unplugged_ns && !replugged_ns && now_ns >= *unplugged_ns + replug_after_ns) {
      present_ = true;
      replugged_ns = *unplugged_ns + replug_after_ns;  // when it appeared, not when seen
      next_frame_ns = now_ns + period_ns;
    }
  }
  std::uint32_t image_bytes() const {
    if (format_ == V4L2_PIX_FMT_YUYV) return static_cast<std::uint32_t>((2 * width + 8) * height);
    if (format_ == V4L2_PIX_FMT_GREY) return static_cast<std::uint32_t>((width + 4) * height);
    return static_cast<std::uint32_t>(width * height * 3 + 4096);  // room for a JPEG
  }

  /// The device exposes frame `exposed` into the first queued buffer (or loses it).
  void expose() {
    const std::uint64_t k = exposed++;
    const std::uint32_t seq = sequence_++;
    const TimestampNs due = next_frame_ns;
    next_frame_ns += period_ns;
    if (skip_frames.count(k) || queued_.empty()) return;
    const TimestampNs t = due + (stamp_offset.count(k) ? stamp_offset.at(k) : 0);
    const unsigned index = queued_.front();
    queued_.pop_front();
    std::vector<std::uint8_t>& buf = buffers_[index];
    std::uint32_t used = fill(buf, value_of(k));
    v4l2_buffer b{};
    b.index = index;
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.sequence = seq;
    b.flags = timestamp_flags | V4L2_BUF_FLAG_DONE;
    if (error_frames.count(k)) b.flags |= V4L2_BUF_FLAG_ERROR;
    if (short_frames.count(k)) used = 10;
    b.bytesused = used;
    b.length = static_cast<__u32>(buf.size());
    b.timestamp.tv_sec = t / kNanosecondsPerSecond;
    b.timestamp.tv_usec = (t % kNanosecondsPerSecond) / 1000;
    stamp_of[k] = static_cast<TimestampNs>(b.timestamp.tv_sec) * kNanosecondsPerSecond +
                  static_cast<TimestampNs>(b.timestamp.tv_usec) * 1000;
    if (eagain_frames.count(k)) pending_eagain_ = true;
    done_.push_back(b);
  }

  std::uint32_t fill(std::vector<std::uint8_t>& buf, std::uint8_t v) const {
    if (format_ == V4L2_PIX_FMT_GREY) {
      std::fill(buf.begin(), buf.end(), v);
      return static_cast<std::uint32_t>(buf.size());
    }
    if (format_ == V4L2_PIX_FMT_YUYV) {
      for (std::size_t i = 0; i < buf.size(); ++i) buf[i] = i % 2 == 0 ? v : 128;
      return static_cast<std::uint32_t>(buf.size());
    }
    std::vector<std::uint8_t> jpeg;
    cv::imencode(".jpg", cv::Mat(height, width, CV_8UC1, cv::Scalar(v)), jpeg);
    if (jpeg.size() > buf.size()) return 0;
    std::copy(jpeg.begin(), jpeg.end(), buf.begin());
    return static_cast<std::uint32_t>(jpeg.size());
  }

  bool present_ = true;
  int fd_ = -1, next_fd_ = 100;
  bool streaming_ = false;
  bool pending_eagain_ = false;
  std::uint32_t format_ = V4L2_PIX_FMT_GREY;
  std::uint32_t sequence_ = 0;
  std::vector<std::vector<std::uint8_t>> buffers_;
  std::deque<unsigned> queued_;
  std::deque<v4l2_buffer> done_;
};

}  // namespace geoposed::drivers::testing
