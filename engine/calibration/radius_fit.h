#pragma once
// The material's scattering radius from a registered photo of the calibration plate: the
// engine's Gaussian radius (ScatteringOptions::radius_mm, 0.246 x a path tracer's random-walk
// radius) under which the engine's print model (engine/calibration/plate_model.h) best
// reproduces how each groove and bump of the photo shades.
//
// Per feature, its cross-section profile: luminance at 61 points across its cell, averaged over
// the middle half of its length, for the photo and for the model, each divided by its own mean
// on the flat border beside the feature (so the light's level and slow fall-off do not count,
// and the colour, which scattering does not blur, is the same under both). The model's profile
// is smoothed by a Gaussian of 0.55 photo pixels across the feature: the pixel's own width
// (sigma 0.29 px) and the bilinear reading between pixels (0.41 px) that the photo's profile
// went through. The error of a radius is the mean over features of the mean squared difference
// of the two profiles, after each row's predicted contrast is scaled to fit (free_amplitude,
// below). The search: 10 radii spaced evenly in log between min and max radius,
// then golden-section search in log radius around the best, to 0.5 %.

#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "engine/base/run_control.h"
#include "engine/calibration/calibration_plate.h"
#include "engine/calibration/plate_model.h"
#include "engine/calibration/plate_photo.h"

namespace countershade {

struct RadiusFitOptions {
  double min_radius_mm = 0.02, max_radius_mm = 3.0;
  /// Each row's (grooves', bumps') predicted contrast scaled by the factor that fits the photo
  /// best, so the radius is read from how contrast varies with the features' width alone. On
  /// by default: in a path tracer the plate's features show about half the contrast the
  /// engine's model gives them (scales 0.4 to 0.7 at every radius, tests/fidelity/README.md,
  /// "Material calibration"), and with the model's contrast kept the fit runs to the end of
  /// its range.
  bool free_amplitude = true;
  PlateModelOptions model;
};

struct FeatureFit {
  PlateFeature feature;
  double rms_error = 0;           // of the normalised profile at the fitted radius
  double contrast_photo = 0;      // the profile's largest departure from the flat, photo
  double contrast_predicted = 0;  // the same, model at the fitted radius
};

struct RadiusFit {
  double radius_mm = 0;       // the engine's Gaussian scattering radius
  double walk_radius_mm = 0;  // radius_mm / 0.246: a random-walk radius (knife-edge measure)
  double rms_error = 0;       // over all features' profiles, at radius_mm
  double explained = 0;       // 1 - error / the profiles' own variance about the flat: 1 = exact
  bool at_bound = false;      // the best radius is at min or max: the material is out of range
  double amplitude_grooves = 1, amplitude_bumps = 1;  // the fitted scales (1 when not free)
  std::vector<FeatureFit> features;
  ToneCurve tone;
  double mm_per_px = 0;  // at the plate's centre
  int evaluations = 0;
};

/// Fits the radius. Throws Canceled through control.
RadiusFit fit_radius(const PlatePhoto& photo, const CalibrationPlate& plate,
                     const RadiusFitOptions& options = {}, const RunControl& control = {});

/// The same with a model already built for the plate and the photo's light.
RadiusFit fit_radius(const PlatePhoto& photo, const CalibrationPlate& plate,
                     const PlateModel& model, const RadiusFitOptions& options,
                     const RunControl& control = {});

nlohmann::json to_json(const RadiusFit& fit);
/// A few lines for a terminal: the radius, the goodness of fit, a row per feature.
std::string to_text(const RadiusFit& fit);

}  // namespace countershade
