#include "grey_image.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace geoposed::slam {

cv::Mat to_grey8(const cv::Mat& image) {
  if (image.empty() || image.dims != 2) return {};
  cv::Mat eight;
  switch (image.depth()) {
    case CV_8U:
      eight = image;
      break;
    case CV_16U:
      image.convertTo(eight, CV_8U, 1.0 / 256.0);
      break;
    default:
      return {};  // float or signed images: not a camera frame we know how to scale
  }
  cv::Mat grey;
  switch (eight.channels()) {
    case 1:
      grey = eight;
      break;
    case 3:
      cv::cvtColor(eight, grey, cv::COLOR_BGR2GRAY);
      break;
    case 4:
      cv::cvtColor(eight, grey, cv::COLOR_BGRA2GRAY);
      break;
    default:
      return {};
  }
  return grey;
}

}  // namespace geoposed::slam
