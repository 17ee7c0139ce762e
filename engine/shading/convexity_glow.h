#pragma once
// Convexity glow: relief that a scattering material shows by itself. Light that enters the
// sides of a bump leaves through its top after a shorter walk, so fewer absorptions, and a
// crest prints brighter than a flat surface of the same colour under the same light; a groove
// prints darker. An opaque object shows none of this, so the counter-shading must cancel it
// too, or it sharpens the print's relief beyond the original's (a path tracer shows up to
// three times the opaque detail contrast on a plain 50 mm bunny under a cloudy sky).
//
// Measured with corrugated slabs, z = A sin(2 pi x / L), in Blender Cycles' random-walk
// scattering of radius R (tests/fidelity/glow_scene.py): the relative brightening is in phase
// with the height, linear in A, nearly the same under a uniform sky and light from above, and
// a band-pass of the relief whose gain is 2.2 / R for L under R and falls off for L over R:
//     glow = gain / R x n . (p - S[p]),   S = 0.70 G(0.179 R) + 0.30 G(0.613 R)
// with S[p] the heat blur of the vertex positions (a Gaussian of that sigma in the plane) and
// n the unit vertex normal. The two-Gaussian fit matches the measured transfer at L = 0.25 R
// to 4 R within 3 %. R is the material's random-walk radius, radius_mm / 0.246 for the
// engine's Gaussian scattering radius (the knife-edge correspondence, knife_edge.py). The
// result is clamped to [-0.5, 1] so that a spike in a scan cannot blacken its neighbourhood.

#include <span>
#include <vector>

#include "engine/base/mesh.h"
#include "engine/base/run_control.h"
#include "engine/base/vec3.h"
#include "engine/numerical/scattering.h"

namespace countershade {

struct GlowModel {
  double gain = 2.24;  // relative brightening per unit of relief height / R, at fine scales
  double fine_sigma = 0.179, coarse_sigma = 0.613;  // of the smoothing S, times R
  double fine_weight = 0.70;
  /// The engine's Gaussian scattering radius per unit of random-walk radius R.
  double gaussian_per_walk_radius = 0.246;
};

/// Relative brightening per vertex (0 on a plane). mesh_mm in millimetres, heat a solver built
/// for it, normals unit vertex normals, radius_mm the engine's (Gaussian) scattering radius.
std::vector<float> convexity_glow(const TriangleMesh& mesh_mm, std::span<const Vec3f> normals,
                                  const HeatDiffusion& heat, double radius_mm,
                                  const GlowModel& model = {}, const RunControl& control = {});

/// What the print shows per unit of albedo: blurred x (1 + glow) + thin, at least 0, each term
/// left out where its field is empty (thin: the thin light, engine/shading/thin_light.h).
std::vector<float> print_shading(std::span<const float> blurred, std::span<const float> glow,
                                 std::span<const float> thin = {});

}  // namespace countershade
