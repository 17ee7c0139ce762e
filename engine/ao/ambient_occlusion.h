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
// a run is deterministic for a seed whatever the thread count (engine/ao/hemisphere_sampling.h).
//
// Estimators. With V(w) = 1 for a ray that escapes and n the vertex normal:
//  - uniform: A = (1/pi) * integral over n's hemisphere of (n.w) V(w) dw. Directions are
//    cosine-weighted around n, so A = (1/k) sum V_i; an open surface gets exactly 1.
//  - top: radiance max(0, w.z). A = integral of (n.w) max(0, w.z) V dw / (2 pi / 3), the
//    latter being what an open surface facing +Z collects. Same directions as uniform, each
//    escaping ray weighted by max(0, w_i.z), divided by the same samples' weight for a surface
//    facing +Z (sum of their cosines), so an open plane facing up gets exactly 1, a vertical
//    one 1/pi, one facing down 0. Rays pointing below the horizon weigh nothing and are not cast.
//  - mixed: a sky of both kinds, A = (1 - s) A_uniform + s A_top for the top share s, from the
//    uniform estimator's rays (all of them cast): each escaping ray weighs (1 - s) / k +
//    s max(0, w_i.z) / (sum of the samples' cosines), exactly the two estimators above on the
//    same directions. An open plane facing up gets 1, a vertical one 1 - s + s / pi. A print's
//    colour is fixed but its light is not: the fidelity benchmark judges prints under a
//    uniform sky and under light from above, and colours made for both serve both
//    (tests/fidelity/README.md).
//  - directional: radiance 1 inside the cone of half-angle spread_deg (clamped to [0, 90])
//    around the light direction d. A = integral over the cone of max(0, n.w) V dw /
//    (pi sin^2 spread), the latter being what an open surface facing d collects. Directions
//    are cosine-weighted around d inside the cone (pdf (d.w) / (pi sin^2 spread)), so
//    A = (1/k) sum max(0, n.w_i) V_i / (d.w_i): a surface facing the light gets 1, an open
//    plane at angle theta to a cone that clears its horizon gets cos(theta).
// Results are clamped to [0, 1]. A vertex whose normal is zero or not finite (isolated) gets 1.
// Each ray starts at p + offset n with tnear = offset, offset = offset_fraction * extent of the
// scene (at least 2^-18 of the vertex's largest coordinate, so parts far from the origin still
// leave their surface).
//
// Two ways to spend fewer rays for the same print (issue 12; both off by default):
//  - max_distance: a ray that meets nothing within it counts as escaped. Counter-shading keeps
//    only d = AO - blur(AO), and occlusion by far-away geometry varies slowly over the surface,
//    so it changes d little; short rays stop early in the BVH.
//  - adaptive: a first pass of first_rays per vertex estimates each vertex's standard error
//    from its own rays (the sample variance of the per-ray contributions over the count, an
//    upper bound for stratified directions); a vertex whose error is above standard_error gets
//    a second, independent bundle (another seed) bringing its total to the smallest
//    first_rays * 2^m that the estimate says is enough, at most `rays`. The two passes are
//    averaged by ray count. A vertex whose first rays all agree gets no more: the regions
//    that are open to the whole sky, or shut, cost first_rays only.

#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <vector>

#include "engine/ao/ray_scene.h"
#include "engine/base/mesh.h"
#include "engine/base/run_control.h"

namespace countershade {

struct Lighting {
  enum class Model { uniform, top, mixed, directional };
  /// uniform: cloudy sky (the paper's default). top: most light from above (+Z after
  /// placement), radiance proportional to the cosine to the zenith. directional: a cone
  /// of light of half-angle spread_deg around direction (grazing light, fig. 7). mixed: both
  /// skies, top_share of it from above.
  Model model = Model::uniform;
  double top_share = 0.5;             // mixed only, in [0, 1]
  Vec3f direction{0.0f, 0.0f, 1.0f};  // towards the light; normalised on use
  double spread_deg = 30.0;
};

enum class SampleSequence { stratified, random };

/// Spend rays where the first ones disagree (see the header's comment).
struct AdaptiveSampling {
  int first_rays = 64;
  double standard_error = 0.01;  // accessibility units, per vertex
};

struct AoOptions {
  /// Rays per vertex; with adaptive sampling, the most any vertex gets.
  int rays = 256;
  Lighting lighting;
  std::uint64_t seed = 1;
  /// stratified (default) or plain independent random directions (for comparisons only).
  SampleSequence sequence = SampleSequence::stratified;
  /// Ray origin offset along the normal and tnear, as a fraction of the scene extent.
  double offset_fraction = 1e-5;
  /// How a vertex's rays go to Embree: as rtcOccluded1M streams (Embree groups them by
  /// octant) or as rtcOccluded16 packets. Same rays, same result; the default is what
  /// tests/benchmarks/ao_bench.cpp measured faster.
  enum class Tracing { stream, packets };
  Tracing tracing = Tracing::stream;
  /// Farthest occluder that counts, in scene units (mm for a placed mesh); positive.
  double max_distance = std::numeric_limits<double>::infinity();
  std::optional<AdaptiveSampling> adaptive;
};

/// Accessibility per vertex in [0, 1]. normals must be unit and one per position. Reports
/// Stage::ambient_occlusion and checks cancellation every few thousand rays.
std::vector<float> ambient_occlusion(const RayScene& scene, std::span<const Vec3f> positions,
                                     std::span<const Vec3f> normals, const AoOptions& options,
                                     const RunControl& control = {});

/// The accessibility and how many rays went to Embree for it (fewer than vertices x rays with
/// adaptive sampling, light from above, or isolated vertices).
struct Occlusion {
  std::vector<float> accessibility;
  std::size_t rays_cast = 0;
};
/// ambient_occlusion(), counted.
Occlusion trace_occlusion(const RayScene& scene, std::span<const Vec3f> positions,
                          std::span<const Vec3f> normals, const AoOptions& options,
                          const RunControl& control = {});

/// One ray as ambient_occlusion() casts it.
struct AoRay {
  Vec3f origin, direction;
  float tnear, tfar;  // tfar: options.max_distance
  float weight;       // what the ray adds to the vertex's accessibility when it escapes
};

/// The rays ambient_occlusion() casts for a vertex at `index` of its positions, in the order it
/// casts them; rays of zero weight are neither cast nor listed, an isolated vertex has none.
/// For benchmarks and tests that trace exactly the engine's rays by other means. Adaptive
/// sampling's rays depend on what the first ones met, so only its first pass is listed.
std::vector<AoRay> ambient_occlusion_rays(const RayScene& scene, const Vec3f& position,
                                          const Vec3f& normal, std::size_t index,
                                          const AoOptions& options);

}  // namespace countershade
