#pragma once
// Counter-shading (paper section 3.3): d = ao - blurred, the shading that scattering takes
// away; normalised robustly by a high percentile of |d| (so one outlier does not flatten
// everything) to dn in about [-1, 1]; then colour = clamp(c * (1 + strength * dn)) for a
// base colour c. For c = 50 % grey this is the paper's mapping: the difference centred on
// 50 % grey. The base may also be the scan's own vertex colours.
//
// Edge cases: when d carries no detail -- it is constant to within 1e-6 (constant AO, or a
// blur that only shifted the field) -- every dn is 0 and each vertex gets its base colour
// (50 % grey by default), normaliser 0. When the percentile of |d| is 0 but d is not
// constant (almost all of it exactly zero), the largest |d| normalises instead.

#include <optional>
#include <span>
#include <vector>

#include "engine/color.h"

namespace countershade {

struct ShadingOptions {
  double strength = 1.0;  // 0.25 subtle ... 1 natural ... 2 and more exaggerated
  Color3f base_color{0.5f, 0.5f, 0.5f};
  /// Per-vertex base colours (the scan's); when non-empty it replaces base_color.
  std::span<const Color3f> base_colors;
  double percentile = 0.98;  // of |d| that maps to dn = 1
};

struct CounterShade {
  std::vector<float> difference;  // d = ao - blurred, per vertex
  float normaliser = 0;           // the percentile of |d| (0 when d is identically zero)
  std::vector<Color3f> colors;    // per vertex
  double clipped_fraction = 0;    // vertices whose colour was clamped in some channel
};

CounterShade counter_shade(std::span<const float> ao, std::span<const float> blurred,
                           const ShadingOptions& options);

}  // namespace countershade
