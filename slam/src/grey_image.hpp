#pragma once
// The one conversion of a camera image to the 8-bit grey image the front end works on
// (FeatureTracker, keyframe descriptors). Internal to the slam library.

#include <opencv2/core/mat.hpp>

namespace geoposed::slam {

/// The 8-bit grey image of `image` (8- or 16-bit, grey, BGR or BGRA), or an empty Mat when
/// it cannot be converted.
cv::Mat to_grey8(const cv::Mat& image);

}  // namespace geoposed::slam
