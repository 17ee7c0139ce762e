#pragma once
// Counter-shading (paper section 3.3): d = ao - blurred, the shading that scattering takes
// away, turned into a colour per vertex from a base colour c (50 % grey by default, or the
// scan's own vertex colours), clamped to [0, 1] per channel. What strength 1 means (the
// amplitude):
//   optimised (the default): the print shows albedo x blurred irradiance (its colour is
//     where light leaves it: a path tracer's random-walk scattering and a knife edge agree,
//     tests/fidelity/README.md). Per vertex, the albedo a that brings that predicted print
//     closest to the target t = blurred + strength x d (at strength 1 the opaque shading ao)
//     with a soft penalty on the colour change,
//         minimise (a blurred - c t)^2 + mu (a - c)^2,   a in [0, 1],
//     a = c (blurred t + mu) / (blurred^2 + mu), clamped (exact for a problem in one
//     variable). mu = (dark_fraction x mean blurred)^2: where the print is bright the
//     correction is almost exactly c t / blurred; where it is dark (blurred well under the
//     mean, e.g. faces turned from the light), whose error is small in absolute terms
//     anyway, the colour eases back to c instead of a ratio of two small numbers. The
//     correction shrinks by itself where scattering takes little away (large prints).
//   balanced: a = c (1 + strength d / blurred), the same without the penalty: at strength 1
//     the print matches the opaque shading exactly wherever no channel clamps. A vertex with
//     blurred = 0 gets c.
//   percentile (the paper's mapping): a = c (1 + strength d / N), N a high percentile of
//     |d|, so d / N is about [-1, 1] whatever the print size; for c = 50 % grey it is the
//     difference centred on 50 % grey. Its effect grows with 1 / N: it over-corrects, by a
//     factor of 2 to 15 in the fidelity benchmark, and most at large prints.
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

enum class ShadingAmplitude { optimised, balanced, percentile };

struct ShadingOptions {
  double strength = 1.0;  // 0.5 subtle ... 1 natural (the opaque look) ... 2 exaggerated
  ShadingAmplitude amplitude = ShadingAmplitude::optimised;
  Color3f base_color{0.5f, 0.5f, 0.5f};
  /// Per-vertex base colours (the scan's); when non-empty it replaces base_color.
  std::span<const Color3f> base_colors;
  double percentile = 0.98;  // of |d| that maps to d / N = 1 (percentile amplitude)
  /// optimised: blurred irradiance, as a fraction of its mean, at which the penalty on the
  /// colour change weighs as much as the print's error (mu above).
  double dark_fraction = 0.25;
};

struct CounterShade {
  std::vector<float> difference;  // d = ao - blurred, per vertex
  float normaliser = 0;         // percentile: N (0 when d is constant); optimised: sqrt(mu); else 0
  std::vector<Color3f> colors;  // per vertex
  std::size_t clamped_vertices = 0;  // vertices whose colour was clamped in some channel
  double clipped_fraction = 0;       // clamped_vertices / vertex count
};

/// "optimised", "balanced" or "percentile"; throws ParamError("amplitude") for anything else.
ShadingAmplitude shading_amplitude_from_string(std::string_view name);
std::string_view shading_amplitude_name(ShadingAmplitude amplitude);

CounterShade counter_shade(std::span<const float> ao, std::span<const float> blurred,
                           const ShadingOptions& options);

/// The occlusion a colour restores when it restores `share` of the occlusion difference:
/// blurred + share x (ao - blurred) per vertex, to pass to counter_shade as its ao (the glow
/// and the rest of what the print shows stay in its `blurred`, corrected in full). Share 1
/// is ao itself; the fidelity benchmark's renders ask for about 0.5 under a uniform sky.
std::vector<float> restored_occlusion(std::span<const float> ao, std::span<const float> blurred,
                                      double share);

}  // namespace countershade
