#pragma once
// The Earth field a magnetometer should see where the filter is, as a model of its error:
// the World Magnetic Model's total intensity and inclination at the first fix
// (core/magnetic_model.hpp), each with a sigma that is the model's own uncertainty plus an
// allowance for the local crustal / urban anomaly the model does not contain.
//
// Used twice (docs/fusion.md, "The field's reference"): as a prior on the vertical field and
// the field norm in the online hard-iron fit (mag_calibration.hpp), which makes the hard
// iron along the turn axis observable for a device that only turns about the vertical; and
// as the reference of the disturbance check, whose tolerance is this sigma combined with the
// calibration's uncertainty, not a fixed percentage.
//
// Invariant: norm_uT > 0, both sigmas > 0, inclination in [-pi/2, pi/2] (positive down).

#include "geoposed/core/magnetic_model.hpp"

namespace geoposed::fusion {

/// The sigmas of the reference: the model's error and the local anomaly's allowance,
/// combined as independent (root sum of squares).
struct MagFieldReferenceConfig {
  /// NOAA's WMM2025 uncertainty estimates (1 sigma, worldwide, incl. the crustal field at
  /// typical places): total intensity ~145 nT, inclination ~0.21 deg.
  double model_norm_sigma_uT = 0.15;
  double model_inclination_sigma_rad = 0.0037;
  /// What the model cannot know about the place: crustal anomalies beyond degree 12 and
  /// the steady field of a city (rebar, pipes, rails) at street level. A sample beyond
  /// this (times the check's sigmas) is a disturbance, not the Earth's field.
  /// Configuration: `fusion.magnetometer.local_anomaly_uT` / `local_anomaly_deg`.
  double anomaly_norm_sigma_uT = 1.0;
  double anomaly_inclination_sigma_rad = 0.0175;  // 1 deg
};

/// The reference field at one place: what the sensor's calibrated field should be.
struct MagFieldReference {
  double norm_uT = 0.0;
  double inclination_rad = 0.0;  ///< below the horizontal, positive down (north)
  double norm_sigma_uT = 0.0;
  double inclination_sigma_rad = 0.0;
  /// The vertical field (up component, < 0 in the north) and its sigma, through
  /// Z_up = -F sin(I).
  double vertical_up_uT() const;
  double vertical_sigma_uT() const;
};

/// The model's field as a reference (sigmas from config).
MagFieldReference mag_field_reference(const MagneticElements& model,
                                      const MagFieldReferenceConfig& config = {});

}  // namespace geoposed::fusion
