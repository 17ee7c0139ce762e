#pragma once
// Counter-shading (paper section 3.3): d = ao - blurred, the shading that scattering takes
// away, turned into colour = clamp(c * (1 + strength * d / N)) for a base colour c (50 % grey
// by default, or the scan's own vertex colours), clamped to [0, 1] per channel. Two choices of
// the amplitude N:
//   percentile (the paper's mapping, the default): N = a high percentile of |d|, robust to
//     outliers, so d / N is about [-1, 1] whatever the print size; for c = 50 % grey it is
//     the difference centred on 50 % grey. Its physical effect grows with 1 / N: at large
//     prints, where scattering takes little away, it over-corrects.
//   balanced: N = blurred, per vertex. The print shows albedo x blurred irradiance, and
//     c (1 + d / blurred) x blurred = c x ao: at strength 1 the print matches the opaque
//     shading exactly wherever no channel clamps. Strength keeps its meaning: below 1 a
//     partial correction, above 1 an exaggeration. A vertex with blurred = 0 gets c.
//
// Edge cases of the percentile amplitude: when d carries no detail -- it is constant to within 1e-6
// (constant AO, or a blur that only shifted the field) -- every dn is 0 and each vertex gets its
// base colour (50 % grey by default), normaliser 0. When the percentile of |d| is 0 but d is not
// constant (almost all of it exactly zero), the largest |d| normalises instead.

#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "engine/base/color.h"

namespace countershade {

enum class ShadingAmplitude { percentile, balanced };

struct ShadingOptions {
  double strength = 1.0;  // 0.25 subtle ... 1 natural ... 2 and more exaggerated
  ShadingAmplitude amplitude = ShadingAmplitude::percentile;
  Color3f base_color{0.5f, 0.5f, 0.5f};
  /// Per-vertex base colours (the scan's); when non-empty it replaces base_color.
  std::span<const Color3f> base_colors;
  double percentile = 0.98;  // of |d| that maps to d / N = 1 (percentile amplitude)
};

struct CounterShade {
  std::vector<float> difference;  // d = ao - blurred, per vertex
  float normaliser = 0;           // the percentile of |d| (0 when d is constant, or for balanced)
  std::vector<Color3f> colors;    // per vertex
  std::size_t clamped_vertices = 0;  // vertices whose colour was clamped in some channel
  double clipped_fraction = 0;       // clamped_vertices / vertex count
};

/// "percentile" or "balanced"; throws ParamError("amplitude") for anything else.
ShadingAmplitude shading_amplitude_from_string(std::string_view name);
std::string_view shading_amplitude_name(ShadingAmplitude amplitude);

CounterShade counter_shade(std::span<const float> ao, std::span<const float> blurred,
                           const ShadingOptions& options);

}  // namespace countershade
