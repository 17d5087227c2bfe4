#include "geoposed/images/session_images.hpp"

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "geoposed/core/error.hpp"

namespace geoposed {

void write_frame(SessionWriter& writer, const CameraFrame& frame, const cv::Mat& image) {
  const std::filesystem::path path = writer.camera_image_path(frame);
  // Fast, lossless, deterministic compression settings.
  if (!cv::imwrite(path.string(), image, {cv::IMWRITE_PNG_COMPRESSION, 1}))
    throw InputError(path, "cannot write image");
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
