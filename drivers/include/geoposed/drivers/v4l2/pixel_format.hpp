#pragma once
// The pixel formats the V4L2 driver decodes, and the decoding of one captured buffer into
// an 8-bit grey image (what SLAM's front end works on).
//
//   GREY   8-bit luma, rows `bytes_per_line` apart: copied.
//   YUYV   4:2:2 packed (Y0 U Y1 V): the Y bytes (OpenCV cvtColor COLOR_YUV2GRAY_YUY2).
//   MJPG   Motion-JPEG, one JPEG per buffer: OpenCV imdecode, IMREAD_GRAYSCALE.
//
// Bad buffers (too short for the negotiated size, a JPEG that does not decode or decodes
// to another size) give an error string, never an exception or a read past the buffer.

#include <cstddef>
#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>
#include <vector>

namespace geoposed::drivers {

enum class PixelFormat { kGrey, kYuyv, kMjpeg };

/// The V4L2 fourcc (V4L2_PIX_FMT_GREY, _YUYV, _MJPEG).
std::uint32_t fourcc_of(PixelFormat f);
/// The format of a fourcc, if it is one geoposed decodes.
std::optional<PixelFormat> pixel_format_of(std::uint32_t fourcc);
/// "GREY", "YUYV", "MJPG", or the four characters of any other code ("RGB3"; non-printable
/// bytes as '?').
std::string fourcc_name(std::uint32_t fourcc);
/// "GREY" | "YUYV" | "MJPEG" (also "MJPG"), case-insensitive; nullopt otherwise.
std::optional<PixelFormat> parse_pixel_format(const std::string& name);
/// The preference when the configuration leaves the format open: GREY, YUYV, MJPEG.
const std::vector<PixelFormat>& pixel_format_preference();

/// What S_FMT settled on.
struct FrameLayout {
  PixelFormat format = PixelFormat::kGrey;
  int width = 0, height = 0;
  std::size_t bytes_per_line = 0;  ///< 0 for MJPEG
};

/// Checks, without decoding, that `n` bytes (bytesused) of a buffer can be a frame in
/// `layout`: raw formats hold all their rows; an MJPEG frame starts with SOI and ends with
/// EOI (after any zero padding some UVC cameras add). False, with the reason in `error`.
/// What decode_to_grey checks first; a truncated JPEG fails here too.
bool check_frame(const FrameLayout& layout, const std::uint8_t* data, std::size_t n,
                 std::string& error);

/// Decodes `n` bytes (bytesused) of a buffer in `layout` into `grey` (CV_8UC1,
/// width x height, its own memory). False, with the reason in `error`, for a bad buffer.
bool decode_to_grey(const FrameLayout& layout, const std::uint8_t* data, std::size_t n,
                    cv::Mat& grey, std::string& error);

}  // namespace geoposed::drivers
