#pragma once
// Per-vertex ambient occlusion (paper section 3.2, eq. 4) with Embree any-hit occlusion rays.
//
// Convention, used everywhere in this project: the value is ACCESSIBILITY, 1 = fully lit,
// 0 = fully occluded. It is the cosine-weighted irradiance from the lighting environment,
// divided by that of an unoccluded surface facing the light, so an open plane facing up gets
// exactly 1 under the uniform sky and a vertex at the foot of a wall 0.5.
//
// Directions are stratified low-discrepancy samples, rotated per vertex (Cranley-Patterson
// with a per-vertex hash of the seed), so noise falls faster than with plain random rays and
// a run is deterministic for a seed whatever the thread count.

#include <cstdint>
#include <span>
#include <vector>

#include "engine/mesh.h"
#include "engine/ray_scene.h"
#include "engine/run_control.h"

namespace countershade {

struct Lighting {
  enum class Model { uniform, top, directional };
  /// uniform: cloudy sky (the paper's default). top: most light from above (+Z after
  /// placement), radiance proportional to the cosine to the zenith. directional: a cone
  /// of light of half-angle spread_deg around direction (grazing light, fig. 7).
  Model model = Model::uniform;
  Vec3f direction{0.0f, 0.0f, 1.0f};  // towards the light; normalised on use
  double spread_deg = 30.0;
};

enum class SampleSequence { stratified, random };

struct AoOptions {
  int rays = 256;
  Lighting lighting;
  std::uint64_t seed = 1;
  /// stratified (default) or plain independent random directions (for comparisons only).
  SampleSequence sequence = SampleSequence::stratified;
  /// Ray origin offset along the normal and tnear, as a fraction of the scene extent.
  double offset_fraction = 1e-5;
};

/// Accessibility per vertex in [0, 1]. normals must be unit and one per position. Reports
/// Stage::ambient_occlusion and checks cancellation every few thousand rays.
std::vector<float> ambient_occlusion(const RayScene& scene, std::span<const Vec3f> positions,
                                     std::span<const Vec3f> normals, const AoOptions& options,
                                     const RunControl& control = {});

}  // namespace countershade
