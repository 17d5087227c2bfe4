#include "geoposed/slam/keyframe_descriptors.hpp"

#include "grey_image.hpp"

#include <bit>
#include <cstring>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

namespace geoposed::slam {
namespace {

constexpr int kPatchSize = 31;  // ORB's default patch and border


}  // namespace

DescriptorMap compute_descriptors(const cv::Mat& image, const std::vector<Feature>& features) {
  DescriptorMap out;
  const cv::Mat grey = to_grey8(image);
  if (grey.empty() || features.empty()) return out;
  std::vector<cv::KeyPoint> keypoints;
  keypoints.reserve(features.size());
  for (std::size_t i = 0; i < features.size(); ++i) {
    const Eigen::Vector2d& px = features[i].pixel;
    if (!px.allFinite()) continue;
    cv::KeyPoint kp(static_cast<float>(px.x()), static_cast<float>(px.y()),
                    static_cast<float>(kPatchSize), 0.0F);
    kp.octave = 0;
    kp.class_id = static_cast<int>(i);  // survives ORB's border filter and reordering
    keypoints.push_back(kp);
  }
  // One pyramid level: the descriptors of the given keypoints at full resolution.
  cv::Ptr<cv::ORB> orb = cv::ORB::create(static_cast<int>(keypoints.size()), 1.2F, 1, kPatchSize, 0,
                                         2, cv::ORB::HARRIS_SCORE, kPatchSize);
  cv::Mat descriptors;
  orb->compute(grey, keypoints, descriptors);
  if (descriptors.empty() || descriptors.type() != CV_8U || descriptors.cols != 32) return out;
  for (int r = 0; r < descriptors.rows; ++r) {
    const int i = keypoints[static_cast<std::size_t>(r)].class_id;
    if (i < 0 || static_cast<std::size_t>(i) >= features.size()) continue;
    OrbDescriptor d;
    std::memcpy(d.data(), descriptors.ptr<std::uint8_t>(r), d.size());
    out[features[static_cast<std::size_t>(i)].id] = d;
  }
  return out;
}

int hamming_distance(const OrbDescriptor& a, const OrbDescriptor& b) {
  int n = 0;
  for (std::size_t i = 0; i < a.size(); i += 8) {
    std::uint64_t x = 0, y = 0;
    std::memcpy(&x, a.data() + i, 8);
    std::memcpy(&y, b.data() + i, 8);
    n += std::popcount(x ^ y);
  }
  return n;
}

}  // namespace geoposed::slam
