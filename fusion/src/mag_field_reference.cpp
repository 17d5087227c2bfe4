#include "geoposed/fusion/mag_field_reference.hpp"

#include <cmath>
#include <numbers>

namespace geoposed::fusion {

double MagFieldReference::vertical_up_uT() const { return -norm_uT * std::sin(inclination_rad); }

double MagFieldReference::vertical_sigma_uT() const {
  return std::hypot(std::sin(inclination_rad) * norm_sigma_uT,
                    norm_uT * std::cos(inclination_rad) * inclination_sigma_rad);
}

MagFieldReference mag_field_reference(const MagneticElements& model,
                                      const MagFieldReferenceConfig& config) {
  MagFieldReference r;
  r.norm_uT = model.total_intensity_nT * 1e-3;
  r.inclination_rad = model.inclination_deg * (std::numbers::pi / 180.0);
  r.norm_sigma_uT = std::hypot(config.model_norm_sigma_uT, config.anomaly_norm_sigma_uT);
  r.inclination_sigma_rad =
      std::hypot(config.model_inclination_sigma_rad, config.anomaly_inclination_sigma_rad);
  return r;
}

}  // namespace geoposed::fusion
