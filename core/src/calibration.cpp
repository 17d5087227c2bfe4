#include "geoposed/core/calibration.hpp"

#include <cmath>

namespace geoposed {

std::optional<DistortionModel> parse_distortion_model(const std::string& name) {
  if (name == "none") return DistortionModel::kNone;
  if (name == "radtan" || name == "radial-tangential") return DistortionModel::kRadTan;
  if (name == "equidistant" || name == "equi") return DistortionModel::kEquidistant;
  return std::nullopt;
}

std::optional<std::pair<int, int>> image_size(double width, double height) {
  const auto side = [](double v) { return v >= 1 && v <= kMaxImageSide && v == std::floor(v); };
  if (!side(width) || !side(height)) return std::nullopt;
  return std::pair{static_cast<int>(width), static_cast<int>(height)};
}

std::string to_string(DistortionModel model) {
  switch (model) {
    case DistortionModel::kNone:
      return "none";
    case DistortionModel::kRadTan:
      return "radtan";
    case DistortionModel::kEquidistant:
      return "equidistant";
  }
  return "none";
}

}  // namespace geoposed
