#pragma once
// The measured detail score: how much of the fine shading detail of the ideal, opaque part
// survives in the print. Over the surface, area-weighted, it is the correlation between the
// high-pass part of the opaque shading and the high-pass part of a simulated print:
//   opaque shading  O = albedo_base x ao
//   plain print     P = albedo_base x blurred              (uniform base colour, or the scan's)
//   enhanced print  E = albedo(colours) x blurred          (the counter-shaded colours)
//   high-pass       h(f) = f - blur(f), the job's scattering blur (heat: at radius_mm;
//                   laplacian: the same iterations of eq. 1)
//   score           corr_area(h(O), h(P)) and corr_area(h(O), h(E)), each in [-1, 1]
// Albedo is a colour's luminance (Rec. 709 weights). A print's appearance is its albedo times
// the blurred irradiance: pigment sits at the surface, light is spread underneath it.
// At strength 0 the colours are the base colour, E equals P and the scores are equal exactly.
// A field without high-pass content (a constant) has no correlation: its score is 0.

#include <span>

#include "engine/base/color.h"
#include "engine/base/mesh.h"
#include "engine/base/run_control.h"
#include "engine/numerical/scattering.h"

namespace countershade {

struct DetailScore {
  double plain = 0;  // "fine detail visible: 0.41 plain -> 0.87 enhanced"
  double enhanced = 0;
};

/// mesh_mm as placed for printing; ao and blurred (ao after `scattering`), colors the colours
/// to print, one per vertex. heat: a solver already built for mesh_mm, reused for the heat
/// model (else one is built). base_colors: the scan's colours when the job printed on them;
/// empty for a uniform base colour (whose value then does not matter: a correlation ignores
/// scale). Checks cancellation; reports no progress of its own.
DetailScore detail_score(const TriangleMesh& mesh_mm, std::span<const float> ao,
                         std::span<const float> blurred, std::span<const Color3f> colors,
                         const ScatteringOptions& scattering, const RunControl& control = {},
                         const HeatDiffusion* heat = nullptr,
                         std::span<const Color3f> base_colors = {});

/// Rec. 709 luminance of a linear RGB colour.
inline float luminance(const Color3f& c) {
  return 0.2126f * c.r + 0.7152f * c.g + 0.0722f * c.b;
}

}  // namespace countershade
