#include "geoposed/drivers/v4l2/pixel_format.hpp"

#include <linux/videodev2.h>

#include <algorithm>
#include <cctype>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace geoposed::drivers {

std::uint32_t fourcc_of(PixelFormat f) {
  switch (f) {
    case PixelFormat::kGrey:
      return V4L2_PIX_FMT_GREY;
    case PixelFormat::kYuyv:
      return V4L2_PIX_FMT_YUYV;
    case PixelFormat::kMjpeg:
      return V4L2_PIX_FMT_MJPEG;
  }
  return 0;
}

std::optional<PixelFormat> pixel_format_of(std::uint32_t fourcc) {
  for (PixelFormat f : pixel_format_preference())
    if (fourcc_of(f) == fourcc) return f;
  return std::nullopt;
}

std::string fourcc_name(std::uint32_t fourcc) {
  std::string s;
  for (int i = 0; i < 4; ++i) {
    const char c = static_cast<char>((fourcc >> (8 * i)) & 0xff);
    s += std::isprint(static_cast<unsigned char>(c)) ? c : '?';
  }
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

std::optional<PixelFormat> parse_pixel_format(const std::string& name) {
  std::string u = name;
  std::transform(u.begin(), u.end(), u.begin(),
                 [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  if (u == "GREY" || u == "GRAY") return PixelFormat::kGrey;
  if (u == "YUYV") return PixelFormat::kYuyv;
  if (u == "MJPEG" || u == "MJPG") return PixelFormat::kMjpeg;
  return std::nullopt;
}

const std::vector<PixelFormat>& pixel_format_preference() {
  static const std::vector<PixelFormat> v = {PixelFormat::kGrey, PixelFormat::kYuyv,
                                             PixelFormat::kMjpeg};
  return v;
}

namespace {

/// Bytes per row of a raw (GREY/YUYV) frame: the driver's bytesperline, at least the pixels'.
std::size_t raw_stride(const FrameLayout& layout) {
  const std::size_t pixel_bytes = layout.format == PixelFormat::kGrey ? 1 : 2;
  return std::max(layout.bytes_per_line, static_cast<std::size_t>(layout.width) * pixel_bytes);
}

/// The bytes a raw frame needs: every row but the last at the stride, the last its pixels.
std::size_t raw_frame_bytes(const FrameLayout& layout) {
  const std::size_t pixel_bytes = layout.format == PixelFormat::kGrey ? 1 : 2;
  return raw_stride(layout) * (static_cast<std::size_t>(layout.height) - 1) +
         static_cast<std::size_t>(layout.width) * pixel_bytes;
}

}  // namespace

bool check_frame(const FrameLayout& layout, const std::uint8_t* data, std::size_t n,
                 std::string& error) {
  const int w = layout.width, h = layout.height;
  if (w <= 0 || h <= 0 || !data) {
    error = "no frame layout";
    return false;
  }
  switch (layout.format) {
    case PixelFormat::kGrey:
    case PixelFormat::kYuyv: {
      const std::size_t need = raw_frame_bytes(layout);
      if (n < need) {
        error = "short buffer: " + std::to_string(n) + " bytes, " + std::to_string(w) + "x" +
                std::to_string(h) + " " + fourcc_name(fourcc_of(layout.format)) + " needs " +
                std::to_string(need);
        return false;
      }
      return true;
    }
    case PixelFormat::kMjpeg: {
      if (n < 4 || data[0] != 0xFF || data[1] != 0xD8) {
        error = "not a JPEG (no SOI marker)";
        return false;
      }
      std::size_t end = n;
      while (end > 2 && data[end - 1] == 0x00) --end;  // UVC padding after EOI
      if (end < 4 || data[end - 2] != 0xFF || data[end - 1] != 0xD9) {
        error = "truncated JPEG (no EOI marker)";
        return false;
      }
      return true;
    }
  }
  error = "unknown format";
  return false;
}

bool decode_to_grey(const FrameLayout& layout, const std::uint8_t* data, std::size_t n,
                    cv::Mat& grey, std::string& error) {
  if (!check_frame(layout, data, n, error)) return false;
  const int w = layout.width, h = layout.height;
  switch (layout.format) {
    case PixelFormat::kGrey:
    case PixelFormat::kYuyv: {
      const std::size_t stride = raw_stride(layout);
      // The views do not copy; the result does (the buffer goes back to the kernel).
      auto* p = const_cast<std::uint8_t*>(data);
      if (layout.format == PixelFormat::kGrey)
        cv::Mat(h, w, CV_8UC1, p, stride).copyTo(grey);
      else
        cv::cvtColor(cv::Mat(h, w, CV_8UC2, p, stride), grey, cv::COLOR_YUV2GRAY_YUY2);
      return true;
    }
    case PixelFormat::kMjpeg: {
      cv::Mat decoded;
      try {
        decoded = cv::imdecode(
            cv::Mat(1, static_cast<int>(n), CV_8UC1, const_cast<std::uint8_t*>(data)),
            cv::IMREAD_GRAYSCALE);
      } catch (const cv::Exception& e) {
        error = std::string("JPEG does not decode: ") + e.what();
        return false;
      }
      if (decoded.empty()) {
        error = "JPEG does not decode";
        return false;
      }
      if (decoded.cols != w || decoded.rows != h) {
        error = "JPEG is " + std::to_string(decoded.cols) + "x" + std::to_string(decoded.rows) +
                ", the stream " + std::to_string(w) + "x" + std::to_string(h);
        return false;
      }
      grey = decoded;
      return true;
    }
  }
  error = "unknown format";
  return false;
}

}  // namespace geoposed::drivers
