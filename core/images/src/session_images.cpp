#include "geoposed/images/session_images.hpp"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "geoposed/core/error.hpp"

namespace geoposed {
namespace {
std::string reason(int err) {
  return err != 0 ? std::string(": ") + std::strerror(err) : std::string();
}
}  // namespace

void write_frame(SessionWriter& writer, const CameraFrame& frame, const cv::Mat& image) {
  const std::filesystem::path path = writer.camera_image_path(frame);
  // Fast, lossless, deterministic compression settings.
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", image, png, {cv::IMWRITE_PNG_COMPRESSION, 1}))
    throw InputError(path, "cannot encode image");
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    errno = 0;
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(tmp, "cannot create image" + reason(errno));
    out.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
    out.flush();
    if (!out) {
      const int err = errno;
      out.close();
      std::filesystem::remove(tmp);
      throw InputError(tmp, "cannot write image" + reason(err));
    }
  }
  // In place under its name before its row exists: a row always names a whole image.
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw InputError(path, "cannot rename the image into place: " + ec.message());
  writer.write(frame);
}

cv::Mat load_image(const CameraFrame& frame) {
  if (!std::filesystem::is_regular_file(frame.image_path))
    throw InputError(frame.image_path, "image missing");
  cv::Mat image = cv::imread(frame.image_path.string(), cv::IMREAD_UNCHANGED);
  if (image.empty()) throw InputError(frame.image_path, "not a readable image");
  return image;
}

}  // namespace geoposed
