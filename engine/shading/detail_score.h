#pragma once
// The predicted detail score: how close a print's fine shading comes to the opaque object's,
// by the fast print model that tests/fidelity checks against a path tracer. Over the surface,
// area-weighted:
//   opaque shading  O  = base x ao
//   plain print     P0 = base x shading                (uniform base colour, or the scan's)
//   enhanced print  P1 = albedo(colours) x shading
//   shading         what the print shows per unit of albedo: blurred x (1 + convexity glow)
//                   (engine/shading/convexity_glow.h), or blurred where no glow is modelled
//   high-pass       h(f) = f - G(f), G the heat blur of band_mm (1 mm: the benchmark's middle band)
//   error           ||h(P) - h(O)|| / ||h(O)||, 0 = the opaque detail exactly; above 1 the print
//                   is further from it than a print with no detail at all would be
//   score           max(0, 1 - error), for plain and enhanced
// Albedo is a colour's luminance (Rec. 709 weights). At strength 0 the colours are the base
// colour, P1 equals P0 and the two scores are equal exactly. Opaque shading without fine detail
// (h(O) = 0) has nothing to show: errors and scores 0.

#include <functional>
#include <span>
#include <vector>

#include "engine/base/color.h"
#include "engine/base/mesh.h"
#include "engine/base/run_control.h"
#include "engine/numerical/scattering.h"

namespace countershade {

struct DetailScore {
  double plain = 0;  // "fine detail as in the original: 0.41 plain -> 0.87 enhanced"
  double enhanced = 0;
  double plain_error = 0;  // the E of the fidelity benchmark, predicted
  double enhanced_error = 0;
  double band_mm = 1.0;
};

struct DetailScoreInputs {
  std::span<const float> ao;        // the opaque shading's irradiance, per vertex
  std::span<const float> shading;   // what the print shows per unit albedo, per vertex
  std::span<const Color3f> colors;  // the colours to print
  /// The scan's colours when the job printed on them; empty for the uniform base_albedo.
  std::span<const Color3f> base_colors;
  float base_albedo = 0.5f;
  double band_mm = 1.0;
};

/// mesh_mm as placed for printing. heat: a solver already built for mesh_mm, or null (one is
/// built). Checks cancellation; reports no progress of its own.
DetailScore detail_score(const TriangleMesh& mesh_mm, const DetailScoreInputs& inputs,
                         const RunControl& control = {}, const HeatDiffusion* heat = nullptr);

/// The band's blur G of each field, per point (for texture_detail_score).
using DetailLowPass =
    std::function<std::vector<std::vector<float>>(std::span<const std::span<const float>>)>;

/// The detail score of a texture output, at shading points finer than the mesh's vertices
/// (engine/pipeline/texel_stage.h) rather than per vertex: the colour printed at a point is
/// clamp(base x gain), as the texture shading multiplies each texel by the gain interpolated
/// there (engine/shading/texture_shading.h), base the scan's colour at the point (linear). ao
/// and shading are the fine occlusion and what the print shows there, area_mm2 the points'
/// lumped areas, low_pass the band's blur at the points (for a million points, through a
/// coarser mesh). Scoring the vertex output's gain, interpolated to the same points, against
/// the same fine occlusion says whether the texture output shows more detail.
DetailScore texture_detail_score(std::span<const double> area_mm2, std::span<const float> ao,
                                 std::span<const float> shading,
                                 std::span<const Color3f> base_colors, std::span<const float> gain,
                                 const DetailLowPass& low_pass, double band_mm = 1.0);

/// Rec. 709 luminance of a linear RGB colour.
inline float luminance(const Color3f& c) {
  return 0.2126f * c.r + 0.7152f * c.g + 0.0722f * c.b;
}

}  // namespace countershade
