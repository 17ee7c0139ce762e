#pragma once
// Thin light: what a scattering material passes through its thin parts. Light that enters one
// face of a part thinner than a few random-walk radii leaves partly through the opposite face,
// so a thin part's lit face keeps less of its own light and its far face shows light it never
// received: a print's thin ear or fin lit from behind glows, and the paper's blur (which moves
// light only along the surface) and the convexity glow (relief height) know nothing of it.
//
// Measured with horizontal slabs of thickness t in Blender Cycles' random-walk scattering of
// radius R, albedo 0.5 (tests/fidelity/thin.py), relative to a thick slab of the material
// (which reads 1.009 of a Lambertian face): under light from above the lit top face keeps kept(t)
// of its light and the unlit bottom face shows through(t) of it; under a uniform sky (both faces
// lit) the top face shows kept + through (within 0.002). Both depend on t / R alone (R = 1 and 2 mm
// agree to 0.001), and fit, within 0.025 from t = R / 8 to 16 R,
//     kept(t)    = 1 - kept_loss exp(-t / (kept_length R))
//     through(t) = through_gain exp(-t / (through_length R))
// e.g. at t = R / 2 a face keeps 0.90 of its light and its far face shows 0.57 of it; at
// t = R, 0.99 and 0.19; beyond 3 R nothing passes.
// So, per unit of albedo, a face whose inward normal meets the far surface after t shows
//     thin = (kept(t) - 1) x blurred + through(t) x blurred(far side)
// on top of its blurred irradiance: in the units of the irradiance, 0 on a thick part, and
// positive on a thin part lit on both sides. R = radius_mm / gaussian_per_walk_radius, as for
// the convexity glow (engine/shading/convexity_glow.h).
//
// Off by default (ScatteringOptions::thin_light): the same renderer shows that colour cannot
// cancel this light. A darker slab of its material passes more light, not less (thin.py
// --albedo), so the darker colours the optimised amplitude gives thin parts leave them as
// bright and only add error there (Suzanne's ears, tests/fidelity/README.md). Correcting it
// would need a model of how colour changes translucency, measured on real prints.

#include <span>
#include <vector>

namespace countershade {

struct ThinLightModel {
  double kept_loss = 0.87, kept_length = 0.23;        // of kept(t); length in units of R
  double through_gain = 1.74, through_length = 0.45;  // of through(t); length in units of R
  double gaussian_per_walk_radius = 0.246;            // as GlowModel's
  /// Beyond this many R a part counts as thick: the far side need not be looked for further.
  double max_thickness = 8.0;
};

/// What a lit face of thickness t keeps of its own light, and what its far face shows of it.
double thin_kept(double thickness_mm, double walk_radius_mm, const ThinLightModel& model = {});
double thin_through(double thickness_mm, double walk_radius_mm, const ThinLightModel& model = {});

/// How far to look for a far side: max_thickness walk radii, for the engine's Gaussian
/// scattering radius_mm.
double thin_reach_mm(double radius_mm, const ThinLightModel& model = {});

/// The thin light per vertex. thickness_mm: the distance to the far side along -n (+infinity
/// where none, engine/ao/far_side.h); blurred: the blurred irradiance per vertex;
/// far_blurred: the blurred irradiance at each far side; radius_mm the engine's Gaussian
/// scattering radius (0: no thin light).
std::vector<float> thin_light(std::span<const float> thickness_mm, std::span<const float> blurred,
                              std::span<const float> far_blurred, double radius_mm,
                              const ThinLightModel& model = {});

}  // namespace countershade
