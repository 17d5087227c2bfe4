#pragma once
// Keyframe descriptors: ORB's binary descriptor (OpenCV's rBRIEF, 256 bits) computed at
// a keyframe's tracked features, so that its map points can be recognised from another
// visit of the same place (loop closure, loop_closer.hpp).
//
// The keypoints are the front end's (FeatureTracker's KLT corners), not ORB detections:
// one descriptor per feature id, on the full-resolution image, orientation 0 (the camera
// revisits a place about upright; steering the pattern by a corner's own angle would cost
// distinctiveness and buy nothing here). A feature nearer the image border than ORB's
// patch (31 px) gets no descriptor. Plain functions: no state, deterministic.

#include <array>
#include <cstdint>
#include <map>
#include <opencv2/core/mat.hpp>
#include <vector>

#include "geoposed/slam/feature_tracker.hpp"

namespace geoposed::slam {

/// One ORB descriptor (256 bits).
using OrbDescriptor = std::array<std::uint8_t, 32>;
/// Descriptors of a keyframe's features, by feature id.
using DescriptorMap = std::map<std::uint64_t, OrbDescriptor>;

/// ORB descriptors of `features` in `image` (8-bit grey, BGR or BGRA, or 16-bit; the
/// image the features were tracked in). An image that cannot be converted gives an
/// empty map; so do features outside the image.
DescriptorMap compute_descriptors(const cv::Mat& image, const std::vector<Feature>& features);

/// The number of differing bits, 0..256.
int hamming_distance(const OrbDescriptor& a, const OrbDescriptor& b);

}  // namespace geoposed::slam
