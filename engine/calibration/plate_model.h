#pragma once
// What the engine's print model predicts a photo of the calibration plate shows: the plate's
// ambient occlusion under the photo's light, blurred by the heat model of scattering at a
// candidate radius and brightened by the convexity glow (engine/shading/convexity_glow.h), the
// same "shading" the detail score and the optimised colours use. Built once per plate and
// light (the rays and the heat solver's set-up are the costly parts); shading() then serves
// every radius a fit tries.

#include <optional>
#include <span>
#include <vector>

#include "engine/ao/ambient_occlusion.h"
#include "engine/base/run_control.h"
#include "engine/calibration/calibration_plate.h"
#include "engine/numerical/scattering.h"

namespace countershade {

struct PlateModelOptions {
  Lighting lighting;  // uniform sky by default; top for a photo lit from above
  int rays = 256;
  bool glow = true;  // the convexity glow; off: the paper's blur model alone
};

class PlateModel {
 public:
  PlateModel(const CalibrationPlate& plate, const PlateModelOptions& options,
             const RunControl& control = {});

  /// What the print shows per unit albedo at each vertex of top() (1 on the open flat), for
  /// the engine's Gaussian scattering radius radius_mm.
  std::vector<float> shading(double radius_mm, const RunControl& control = {}) const;

  /// A per-vertex field of top() at a point of the plate, bilinear in its grid cell.
  double at(std::span<const float> field, double x_mm, double y_mm) const;

  const PlateTop& top() const { return top_; }
  std::span<const float> ambient_occlusion() const { return ao_; }

 private:
  PlateTop top_;
  std::vector<Vec3f> normals_;
  std::vector<float> ao_;
  bool glow_;
  std::optional<HeatDiffusion> heat_;
};

}  // namespace countershade
