#include "geoposed/drivers/v4l2/stream.hpp"

#include <fcntl.h>
#include <linux/videodev2.h>

#include <cmath>
#include <cstring>
#include <sstream>

namespace geoposed::drivers {
namespace {

constexpr DurationNs kMaxAge = 5 * kNanosecondsPerSecond;  // a kernel stamp may lag now
// ... but never lead it: the kernel stamps a buffer before it can be dequeued. A stamp
// ahead by more than clock-reading jitter is wrong, and taking it would drop every good
// frame after it until its time had passed (as bad_timestamps).
constexpr DurationNs kMaxAhead = 20'000'000;

std::string errno_text(int neg_errno) { return std::strerror(-neg_errno); }

std::string cstr(const __u8* p, std::size_t n) {
  std::size_t len = 0;
  while (len < n && p[len]) ++len;
  return std::string(reinterpret_cast<const char*>(p), len);
}

}  // namespace

std::string V4l2StreamInfo::describe() const {
  std::ostringstream o;
  o << driver << " '" << card << "', " << layout.width << "x" << layout.height << " "
    << fourcc_name(fourcc_of(layout.format));
  if (rate_hz > 0) o << " @ " << rate_hz << " Hz";
  o << ", " << buffers << " buffers";
  if (exposure_s) o << ", exposure " << *exposure_s * 1e3 << " ms";
  return o.str();
}

V4l2Stream::V4l2Stream(V4l2Syscalls& sys, V4l2StreamConfig config)
    : sys_(sys), config_(std::move(config)) {}

V4l2Stream::~V4l2Stream() { close(); }

bool V4l2Stream::fail(std::string& error, const std::string& what) {
  error = config_.path + ": " + what;
  close();
  return false;
}

bool V4l2Stream::xioctl(unsigned long request, void* arg, const char* name, std::string& error) {
  const int r = sys_.ioctl(fd_, request, arg);
  if (r >= 0) return true;
  return fail(error, std::string(name) + ": " + errno_text(r));
}

bool V4l2Stream::open(std::string& error) {
  close();
  info_ = {};
  last_sequence_.reset();
  const int fd = sys_.open(config_.path.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    error = config_.path + ": " + errno_text(fd);
    return false;
  }
  fd_ = fd;

  v4l2_capability cap{};
  if (!xioctl(VIDIOC_QUERYCAP, &cap, "VIDIOC_QUERYCAP (not a V4L2 device?)", error)) return false;
  const std::uint32_t caps =
      (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
  info_.driver = cstr(cap.driver, sizeof cap.driver);
  info_.card = cstr(cap.card, sizeof cap.card);
  info_.bus_info = cstr(cap.bus_info, sizeof cap.bus_info);
  if (!(caps & V4L2_CAP_VIDEO_CAPTURE)) {
    std::ostringstream o;
    o << "not a single-planar video capture device (" << info_.driver << " '" << info_.card
      << "', device capabilities 0x" << std::hex << caps << ")"
      << ((caps & V4L2_CAP_VIDEO_CAPTURE_MPLANE) ? ": multi-planar capture is not supported"
                                                 : "");
    return fail(error, o.str());
  }
  if (!(caps & V4L2_CAP_STREAMING))
    return fail(error, "the device has no streaming I/O (V4L2_CAP_STREAMING)");

  // Formats offered.
  std::vector<std::uint32_t> offered;
  for (__u32 i = 0; i < 64; ++i) {
    v4l2_fmtdesc d{};
    d.index = i;
    d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    const int r = sys_.ioctl(fd_, VIDIOC_ENUM_FMT, &d);
    if (r == -EINVAL) break;
    if (r < 0) return fail(error, "VIDIOC_ENUM_FMT: " + errno_text(r));
    offered.push_back(d.pixelformat);
  }
  const auto offered_list = [&] {
    std::string s;
    for (std::uint32_t f : offered) s += (s.empty() ? "" : ", ") + fourcc_name(f);
    return s.empty() ? std::string("none") : s;
  };
  const auto offers = [&](PixelFormat f) {
    for (std::uint32_t o : offered)
      if (o == fourcc_of(f)) return true;
    return false;
  };
  std::optional<PixelFormat> chosen;
  if (config_.format) {
    if (!offers(*config_.format))
      return fail(error, "the device offers " + offered_list() + ", not " +
                             fourcc_name(fourcc_of(*config_.format)));
    chosen = config_.format;
  } else {
    for (PixelFormat f : pixel_format_preference())
      if (offers(f)) {
        chosen = f;
        break;
      }
    if (!chosen)
      return fail(error, "the device offers " + offered_list() +
                             "; geoposed decodes GREY, YUYV and MJPG");
  }

  // Size and format.
  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (!xioctl(VIDIOC_G_FMT, &fmt, "VIDIOC_G_FMT", error)) return false;
  if (config_.width > 0 && config_.height > 0) {
    fmt.fmt.pix.width = static_cast<__u32>(config_.width);
    fmt.fmt.pix.height = static_cast<__u32>(config_.height);
  }
  const __u32 asked_w = fmt.fmt.pix.width, asked_h = fmt.fmt.pix.height;
  fmt.fmt.pix.pixelformat = fourcc_of(*chosen);
  fmt.fmt.pix.field = V4L2_FIELD_NONE;
  fmt.fmt.pix.bytesperline = 0;  // the driver's choice
  if (!xioctl(VIDIOC_S_FMT, &fmt, "VIDIOC_S_FMT", error)) return false;
  if (fmt.fmt.pix.pixelformat != fourcc_of(*chosen))
    return fail(error, "asked for " + fourcc_name(fourcc_of(*chosen)) + ", the driver set " +
                           fourcc_name(fmt.fmt.pix.pixelformat) + " (not decoded)");
  if (fmt.fmt.pix.width != asked_w || fmt.fmt.pix.height != asked_h)
    return fail(error, "asked for " + std::to_string(asked_w) + "x" + std::to_string(asked_h) +
                           ", the driver set " + std::to_string(fmt.fmt.pix.width) + "x" +
                           std::to_string(fmt.fmt.pix.height) +
                           " (set width/height to a size the camera has)");
  if (fmt.fmt.pix.width == 0 || fmt.fmt.pix.height == 0 || fmt.fmt.pix.width > 16384 ||
      fmt.fmt.pix.height > 16384)
    return fail(error, "the driver set an unusable size " + std::to_string(fmt.fmt.pix.width) +
                           "x" + std::to_string(fmt.fmt.pix.height));
  info_.layout.format = *chosen;
  info_.layout.width = static_cast<int>(fmt.fmt.pix.width);
  info_.layout.height = static_cast<int>(fmt.fmt.pix.height);
  info_.layout.bytes_per_line = *chosen == PixelFormat::kMjpeg ? 0 : fmt.fmt.pix.bytesperline;

  // Frame rate.
  v4l2_streamparm parm{};
  parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (sys_.ioctl(fd_, VIDIOC_G_PARM, &parm) >= 0) {
    if (config_.rate_hz > 0 && (parm.parm.capture.capability & V4L2_CAP_TIMEPERFRAME)) {
      parm.parm.capture.timeperframe.numerator = 1000;
      parm.parm.capture.timeperframe.denominator =
          static_cast<__u32>(std::lround(config_.rate_hz * 1000));
      if (!xioctl(VIDIOC_S_PARM, &parm, "VIDIOC_S_PARM", error)) return false;
    }
    const auto& tpf = parm.parm.capture.timeperframe;
    if (tpf.numerator > 0 && tpf.denominator > 0)
      info_.rate_hz = static_cast<double>(tpf.denominator) / tpf.numerator;
  }

  // Exposure, for mid-exposure times.
  if (config_.exposure_s)
    info_.exposure_s = config_.exposure_s;
  else
    read_exposure();
  exposure_read_ns_.reset();

  // The buffer ring.
  v4l2_requestbuffers req{};
  req.count = config_.buffers;
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  if (!xioctl(VIDIOC_REQBUFS, &req, "VIDIOC_REQBUFS (memory-mapped streaming)", error))
    return false;
  if (req.count < 2 || req.count > 32)
    return fail(error, "VIDIOC_REQBUFS gave " + std::to_string(req.count) + " buffers (2..32 needed)");
  for (__u32 i = 0; i < req.count; ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (!xioctl(VIDIOC_QUERYBUF, &b, "VIDIOC_QUERYBUF", error)) return false;
    if (b.length == 0) return fail(error, "VIDIOC_QUERYBUF: buffer " + std::to_string(i) + " has length 0");
    void* addr = nullptr;
    const int r = sys_.mmap(b.length, fd_, static_cast<off_t>(b.m.offset), &addr);
    if (r < 0) return fail(error, "mmap of buffer " + std::to_string(i) + ": " + errno_text(r));
    buffers_.push_back({addr, b.length});
  }
  for (__u32 i = 0; i < req.count; ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (!xioctl(VIDIOC_QBUF, &b, "VIDIOC_QBUF", error)) return false;
  }
  info_.buffers = req.count;
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (!xioctl(VIDIOC_STREAMON, &type, "VIDIOC_STREAMON", error)) return false;
  streaming_ = true;
  return true;
}

void V4l2Stream::close() {
  if (fd_ < 0) return;
  if (streaming_) {
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    sys_.ioctl(fd_, VIDIOC_STREAMOFF, &type);
    streaming_ = false;
  }
  for (const Mapping& m : buffers_) sys_.munmap(m.addr, m.length);
  if (!buffers_.empty()) {
    v4l2_requestbuffers req{};
    req.count = 0;
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    sys_.ioctl(fd_, VIDIOC_REQBUFS, &req);
  }
  buffers_.clear();
  sys_.close(fd_);
  fd_ = -1;
}

void V4l2Stream::read_exposure() {
  v4l2_control ctrl{};
  ctrl.id = V4L2_CID_EXPOSURE_ABSOLUTE;
  if (sys_.ioctl(fd_, VIDIOC_G_CTRL, &ctrl) >= 0 && ctrl.value > 0)
    info_.exposure_s = ctrl.value * 100e-6;
  else
    info_.exposure_s.reset();
}

V4l2Stream::Next V4l2Stream::next(int timeout_ms, const std::function<TimestampNs()>& now,
                                  CameraCapture& out, std::string& error) {
  if (fd_ < 0) {
    error = config_.path + ": not open";
    return Next::kLost;
  }
  pollfd p{fd_, POLLIN, 0};
  const int r = sys_.poll(&p, 1, timeout_ms);
  if (r == -EINTR || r == 0) return Next::kNothing;
  if (r < 0) {
    error = config_.path + ": poll: " + errno_text(r);
    return Next::kLost;
  }
  if (p.revents & (POLLERR | POLLHUP | POLLNVAL)) {
    error = config_.path + ": poll: " +
            ((p.revents & POLLNVAL) ? "invalid descriptor" : "error/hang-up (unplugged?)");
    return Next::kLost;
  }
  if (!(p.revents & POLLIN)) return Next::kNothing;

  v4l2_buffer b{};
  b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  b.memory = V4L2_MEMORY_MMAP;
  const int d = sys_.ioctl(fd_, VIDIOC_DQBUF, &b);
  if (d == -EAGAIN) {
    ++stats_.eagain;
    return Next::kNothing;
  }
  if (d == -EINTR) return Next::kNothing;
  if (d < 0) {
    error = config_.path + ": VIDIOC_DQBUF: " + errno_text(d);
    return Next::kLost;
  }
  if (b.index >= buffers_.size()) {
    error = config_.path + ": VIDIOC_DQBUF returned buffer " + std::to_string(b.index) +
            " of " + std::to_string(buffers_.size());
    return Next::kLost;
  }

  // Sequence: a gap is frames the kernel (or the camera) dropped.
  if (last_sequence_ && b.sequence > *last_sequence_ + 1) stats_.dropped += b.sequence - *last_sequence_ - 1;
  last_sequence_ = b.sequence;

  // Time. Auto exposure changes it: the control is read again once a second.
  const TimestampNs now_ns = now();
  if (!config_.exposure_s) {
    if (!exposure_read_ns_) exposure_read_ns_ = now_ns;
    if (now_ns - *exposure_read_ns_ >= kNanosecondsPerSecond) {
      read_exposure();
      exposure_read_ns_ = now_ns;
    }
  }
  TimestampNs t = 0;
  const bool monotonic =
      (b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
  const TimestampNs kernel_t = static_cast<TimestampNs>(b.timestamp.tv_sec) * kNanosecondsPerSecond +
                               static_cast<TimestampNs>(b.timestamp.tv_usec) * 1000;
  const bool plausible = kernel_t >= now_ns - kMaxAge && kernel_t <= now_ns + kMaxAhead;
  if (monotonic && plausible) {
    t = kernel_t;
    if (info_.exposure_s) {
      const DurationNs half = from_seconds(*info_.exposure_s / 2);
      t += (b.flags & V4L2_BUF_FLAG_TSTAMP_SRC_MASK) == V4L2_BUF_FLAG_TSTAMP_SRC_SOE ? half : -half;
    }
  } else {
    ++stats_.host_timestamps;
    t = now_ns - (info_.exposure_s ? from_seconds(*info_.exposure_s / 2) : 0);
  }

  bool deliver = true;
  if (b.flags & V4L2_BUF_FLAG_ERROR) {
    ++stats_.bad_frames;
    last_bad_frame_ = "the driver flagged the buffer (V4L2_BUF_FLAG_ERROR)";
    deliver = false;
  } else if (last_t_ && t <= *last_t_) {
    ++stats_.bad_timestamps;
    deliver = false;
  }
  if (deliver) {
    std::string why;
    const std::size_t used = std::min<std::size_t>(b.bytesused, buffers_[b.index].length);
    const auto* data = static_cast<const std::uint8_t*>(buffers_[b.index].addr);
    out.image.release();
    if (config_.decode ? !decode_to_grey(info_.layout, data, used, out.image, why)
                       : !check_frame(info_.layout, data, used, why)) {
      ++stats_.bad_frames;
      last_bad_frame_ = why;
      deliver = false;
    }
  }
  // The buffer goes back to the kernel before anything else (the image is a copy).
  v4l2_buffer q{};
  q.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  q.memory = V4L2_MEMORY_MMAP;
  q.index = b.index;
  const int qr = sys_.ioctl(fd_, VIDIOC_QBUF, &q);
  if (qr < 0) {
    error = config_.path + ": VIDIOC_QBUF: " + errno_text(qr);
    return Next::kLost;  // a ring without its buffer would starve: reopen
  }
  if (!deliver) return Next::kNothing;
  out.t_ns = t;
  out.device_sequence = b.sequence;
  last_t_ = t;
  ++stats_.frames;
  return Next::kFrame;
}

}  // namespace geoposed::drivers
