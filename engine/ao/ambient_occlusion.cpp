#include "engine/ao/ambient_occlusion.h"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "engine/ao/detail/embree_ray.h"
#include "engine/ao/hemisphere_sampling.h"
#include "engine/base/errors.h"
#include "engine/base/thread_budget.h"

namespace countershade {
namespace {

constexpr int kPacket = 16;
// Rays per rtcOccluded1M call: a whole default bundle, small enough for the stack (12 KiB).
constexpr int kStreamBlock = 256;
// Progress and cancellation are checked after at least this many rays of one worker.
constexpr std::size_t kRaysPerCheck = 4096;
// Floor of the ray offset relative to a vertex's largest coordinate (2^-18, about 32 float
// ulps), so that a part far from the origin still leaves its surface.
constexpr float kOffsetPerMagnitude = 1.0f / 262144.0f;
// Rays are unbounded by default; a longer max_distance than float holds is the same.
constexpr auto kUnbounded = static_cast<double>(std::numeric_limits<float>::infinity());

// What the estimator needs besides the geometry: where the samples' axis is, how each ray
// is weighted, and what an unoccluded surface facing the light would collect.
struct Setup {
  Lighting::Model model;
  AoOptions::Tracing tracing;
  bool random;
  LatticeDirections lattice;
  Frame light_frame;  // directional: the cone's frame; other models use the vertex normal's
  float max_sin;
  float top_share;  // mixed: the share of the sky from above
  std::uint64_t seed;
  float offset;
  float tfar;  // max_distance
  int rays;
};

// A vertex's estimate: the mean and mean square over its rays of the per-ray contribution
// c = rays * w * V / normaliser, whose mean is the accessibility (before clamping).
struct Estimate {
  float mean = 1.0f;
  float mean_square = 1.0f;
  int rays_cast = 0;
};

// Local direction of ray j of a vertex: a table read for the shifted lattice, or a hashed
// independent draw for the random baseline.
struct LatticeSource {
  const float* radius;
  const float* height;
  const float* cos;
  const float* sin;
  void operator()(int j, float& x, float& y, float& z) const {
    const float r = radius[j];
    x = r * cos[j];
    y = r * sin[j];
    z = height[j];
  }
};

struct RandomSource {
  std::uint64_t hash;
  float max_sin;
  void operator()(int j, float& x, float& y, float& z) const {
    const std::uint64_t h = mix_bits(hash ^ (static_cast<std::uint64_t>(j) << 32));
    const Vec3f d = random_cone_direction(unit_float(h), unit_float(h << 24), max_sin);
    x = d.x;
    y = d.y;
    z = d.z;
  }
};

// One vertex's ray bundle: a common origin, the frame the samples are turned into, and how
// each ray is weighted by the lighting model.
template <Lighting::Model M, typename Source>
struct Bundle {
  Vec3f origin;
  float tnear, tfar;
  Vec3f n;
  Frame frame;
  Source source;
  int rays;
  float normaliser;  // the weight an unoccluded surface facing the light collects
  // mixed: a ray weighs uniform_weight + top_scale max(0, d.z), with normaliser = rays, so
  // that the sum is (1 - s) A_uniform + s A_top times rays.
  float uniform_weight = 1.0f;
  float top_scale = 0.0f;

  // Ray j's world direction, and its weight (0 for a ray not worth casting).
  float direction(int j, Vec3f& d) const {
    float x, y, z;
    source(j, x, y, z);
    d = frame.to_world(x, y, z);
    float w = 1.0f;
    if constexpr (M == Lighting::Model::top) {
      w = std::max(d.z, 0.0f);
    } else if constexpr (M == Lighting::Model::mixed) {
      w = uniform_weight + top_scale * std::max(d.z, 0.0f);
    } else if constexpr (M == Lighting::Model::directional) {
      w = std::max(dot(n, d), 0.0f) / z;
    }
    return j < rays ? w : 0.0f;
  }

  // Rays [base, base + 16) in a packet; returns the active lanes.
  int fill(int base, RTCRay16& ray, int* valid, float* weight) const {
    int active = 0;
    for (int l = 0; l < kPacket; ++l) {
      Vec3f d;
      const float w = direction(base + l, d);
      ray.dir_x[l] = d.x;
      ray.dir_y[l] = d.y;
      ray.dir_z[l] = d.z;
      ray.tfar[l] = tfar;
      valid[l] = w > 0.0f ? -1 : 0;
      weight[l] = w;
      active += w > 0.0f;
    }
    return active;
  }

  // The weighted rays among [base, end) as single rays, in order; returns how many.
  int fill(int base, int end, RTCRay* ray, float* weight) const {
    int n = 0;
    for (int j = base; j < end; ++j) {
      Vec3f d;
      const float w = direction(j, d);
      ray[n] = make_occlusion_ray(origin, d, tnear, tfar, static_cast<unsigned>(j));
      weight[n] = w;
      n += w > 0.0f;
    }
    return n;
  }

  // The fields every packet of this bundle shares.
  void start(RTCRay16& ray) const {
    for (int l = 0; l < kPacket; ++l) {
      ray.org_x[l] = origin.x;
      ray.org_y[l] = origin.y;
      ray.org_z[l] = origin.z;
      ray.tnear[l] = tnear;
      ray.time[l] = 0.0f;
      ray.mask[l] = ~0u;
      ray.id[l] = static_cast<unsigned>(l);
      ray.flags[l] = 0;
    }
  }
};

// Calls visit(bundle) with vertex v's ray bundle, or returns false for an isolated vertex
// (no usable normal), which has nothing to be shaded by.
template <Lighting::Model M, typename Visit>
bool with_bundle(const Setup& setup, std::size_t v, const Vec3f& p, const Vec3f& normal,
                 Visit&& visit) {
  const Vec3f n = normalized(normal);
  if (!is_finite(n) || !is_finite(p) || dot(n, n) < 0.25f) return false;

  const float magnitude = std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)});
  const float offset = std::max(setup.offset, kOffsetPerMagnitude * magnitude);
  const Vec3f origin = p + n * offset;
  const std::uint64_t hash = vertex_hash(setup.seed, v);
  const Frame axis = M == Lighting::Model::directional ? setup.light_frame : frame_around(n);
  const auto rays = static_cast<float>(setup.rays);
  // What an open surface facing up collects from the sky above: the samples' cosines.
  const auto mixed = [&](auto bundle, float cosine_sum) {
    if constexpr (M == Lighting::Model::mixed) {
      bundle.uniform_weight = 1.0f - setup.top_share;
      bundle.top_scale = setup.top_share * rays / cosine_sum;
    }
    return bundle;
  };
  if (setup.random) {
    const float expected_cosines = 2.0f / 3.0f * rays;
    const float normaliser = M == Lighting::Model::top ? expected_cosines : rays;
    visit(mixed(Bundle<M, RandomSource>{origin, offset, setup.tfar, n, axis,
                                        RandomSource{hash, setup.max_sin}, setup.rays, normaliser},
                expected_cosines));
    return true;
  }
  const LatticeShift s = setup.lattice.shift(hash);
  const LatticeSource source{
      setup.lattice.radius(s.sub_stratum), setup.lattice.height(s.sub_stratum),
      setup.lattice.azimuth_cos() + s.azimuth_base, setup.lattice.azimuth_sin() + s.azimuth_base};
  const float cosines = setup.lattice.height_sum(s.sub_stratum);
  const float normaliser = M == Lighting::Model::top ? cosines : rays;
  visit(mixed(
      Bundle<M, LatticeSource>{origin, offset, setup.tfar, n, rotated(axis, s.cos_turn, s.sin_turn),
                               source, setup.rays, normaliser},
      cosines));
  return true;
}

// One vertex's estimate: its accessibility is the visible weight of its bundle divided by the
// normaliser (see the header for the estimators). Rays go to Embree as one stream per block of
// the bundle (rtcOccluded1M, which sorts them by octant into coherent groups) or as packets of
// 16. An isolated vertex is lit, with no spread.
template <Lighting::Model M>
Estimate vertex_estimate(RTCScene scene, const Setup& setup, std::size_t v, const Vec3f& p,
                         const Vec3f& normal) {
  Estimate estimate;
  with_bundle<M>(setup, v, p, normal, [&](const auto& bundle) {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    float lit = 0.0f;
    float lit_squares = 0.0f;  // of the weights
    if (setup.tracing == AoOptions::Tracing::stream) {
      alignas(64) RTCRay rays[kStreamBlock];
      float weight[kStreamBlock];
      for (int base = 0; base < bundle.rays; base += kStreamBlock) {
        const int n = bundle.fill(base, std::min(base + kStreamBlock, bundle.rays), rays, weight);
        rtcOccluded1M(scene, &context, rays, static_cast<unsigned>(n), sizeof(RTCRay));
        estimate.rays_cast += n;
        // A hit sets tfar to -inf.
        for (int i = 0; i < n; ++i) {
          const float w = rays[i].tfar >= 0.0f ? weight[i] : 0.0f;
          lit += w;
          lit_squares += w * w;
        }
      }
    } else {
      alignas(64) RTCRay16 ray;
      alignas(64) int valid[kPacket];
      float weight[kPacket];
      bundle.start(ray);
      for (int base = 0; base < bundle.rays; base += kPacket) {
        const int active = bundle.fill(base, ray, valid, weight);
        if (active == 0) continue;
        rtcOccluded16(valid, scene, &context, &ray);
        estimate.rays_cast += active;
        // Inactive lanes keep tfar = +inf and weigh nothing.
        for (int l = 0; l < kPacket; ++l) {
          const float w = ray.tfar[l] >= 0.0f ? weight[l] : 0.0f;
          lit += w;
          lit_squares += w * w;
        }
      }
    }
    const auto k = static_cast<float>(bundle.rays);
    const float scale = k / bundle.normaliser;  // contribution per unit of weight
    estimate.mean = lit / bundle.normaliser;
    estimate.mean_square = lit_squares * scale * scale / k;
  });
  return estimate;
}

// Estimates of the vertices listed in `subset` (every vertex when it is empty) into out, one
// per listed vertex. Each ray counts units_per_ray of the stage's progress.
template <Lighting::Model M>
void trace(RTCScene scene, const Setup& setup, std::span<const Vec3f> positions,
           std::span<const Vec3f> normals, std::span<const std::uint32_t> subset,
           std::span<Estimate> out, StageProgress& progress, double units_per_ray, int threads) {
  const std::size_t count = subset.empty() ? positions.size() : subset.size();
  const double units_per_vertex = units_per_ray * setup.rays;
  // With no budget of its own the run stays in the caller's arena (and the caller's limit).
  with_thread_budget(threads, [&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, 64),
                      [&](const tbb::blocked_range<std::size_t>& range) {
                        const FlushDenormals flush;
                        double pending = 0;
                        for (std::size_t i = range.begin(); i != range.end(); ++i) {
                          const std::size_t v = subset.empty() ? i : subset[i];
                          out[i] = vertex_estimate<M>(scene, setup, v, positions[v], normals[v]);
                          pending += units_per_vertex;
                          if (pending >= kRaysPerCheck) {
                            progress.advance(static_cast<std::size_t>(pending));
                            pending = 0;
                          }
                        }
                        if (pending >= 1) progress.advance(static_cast<std::size_t>(pending));
                      });
  });
}

void trace(RTCScene scene, const Setup& setup, std::span<const Vec3f> positions,
           std::span<const Vec3f> normals, std::span<const std::uint32_t> subset,
           std::span<Estimate> out, StageProgress& progress, double units_per_ray, int threads) {
  switch (setup.model) {
    case Lighting::Model::uniform:
      return trace<Lighting::Model::uniform>(scene, setup, positions, normals, subset, out,
                                             progress, units_per_ray, threads);
    case Lighting::Model::top:
      return trace<Lighting::Model::top>(scene, setup, positions, normals, subset, out, progress,
                                         units_per_ray, threads);
    case Lighting::Model::mixed:
      return trace<Lighting::Model::mixed>(scene, setup, positions, normals, subset, out, progress,
                                           units_per_ray, threads);
    case Lighting::Model::directional:
      return trace<Lighting::Model::directional>(scene, setup, positions, normals, subset, out,
                                                 progress, units_per_ray, threads);
  }
}

// Checks the options and tabulates what every vertex of a run shares.
// rays and seed are the pass's, which adaptive sampling sets apart from the options'.
Setup make_setup(const RayScene& scene, const AoOptions& options, int rays, std::uint64_t seed) {
  if (rays < 1) {
    throw Error("ambient_occlusion: rays must be at least 1, got " + std::to_string(rays));
  }
  if (!(options.offset_fraction >= 0.0)) {
    throw Error("ambient_occlusion: offset_fraction must be non-negative");
  }
  if (!(options.max_distance > 0.0)) {
    throw Error("ambient_occlusion: max_distance must be positive");
  }
  const Lighting& light = options.lighting;
  const bool directional = light.model == Lighting::Model::directional;
  const Vec3f light_dir = normalized(light.direction);
  if (directional && (!is_finite(light_dir) || dot(light_dir, light_dir) < 0.25f)) {
    throw Error("ambient_occlusion: the light direction must be a non-zero vector");
  }
  if (!(light.top_share >= 0.0 && light.top_share <= 1.0)) {
    throw Error("ambient_occlusion: top_share must be in [0, 1]");
  }
  // A cone wider than a hemisphere has no disk mapping; 90 degrees is the whole half sky.
  const double spread_rad = std::clamp(light.spread_deg, 0.0, 90.0) * std::numbers::pi / 180.0;
  const float max_sin = directional ? static_cast<float>(std::sin(spread_rad)) : 1.0f;
  return Setup{light.model,
               options.tracing,
               options.sequence == SampleSequence::random,
               LatticeDirections(rays, max_sin),
               frame_around(light_dir),
               max_sin,
               static_cast<float>(light.top_share),
               seed,
               static_cast<float>(options.offset_fraction * scene.extent()),
               static_cast<float>(std::min(options.max_distance, kUnbounded)),
               rays};
}

Setup make_setup(const RayScene& scene, const AoOptions& options) {
  return make_setup(scene, options, options.rays, options.seed);
}

// The second pass's seed: unrelated to the first's, so its directions are independent.
std::uint64_t second_pass_seed(std::uint64_t seed) {
  return mix_bits(seed ^ 0x9e3779b97f4a7c15ull);
}

float clamped(float a) {
  return std::clamp(a, 0.0f, 1.0f);
}

// The adaptive options' own checks, made whether or not there is anything to trace, so that a
// bad request fails the same way on an empty scene.
void check_adaptive(const AoOptions& options) {
  const AdaptiveSampling& adaptive = *options.adaptive;
  if (adaptive.first_rays < 1 || adaptive.first_rays > options.rays) {
    throw Error("ambient_occlusion: adaptive first_rays must be in [1, rays], got " +
                std::to_string(adaptive.first_rays));
  }
  if (!(adaptive.standard_error > 0.0)) {
    throw Error("ambient_occlusion: adaptive standard_error must be positive");
  }
}

// Adaptive sampling (see the header): the first pass is half of the stage's progress, the
// second pass the other half whatever its size. The options are checked (check_adaptive).
std::size_t adaptive_occlusion(const RayScene& scene, std::span<const Vec3f> positions,
                               std::span<const Vec3f> normals, const AoOptions& options,
                               const RunControl& control, std::span<float> out) {
  const AdaptiveSampling& adaptive = *options.adaptive;
  const int first = adaptive.first_rays;
  const std::size_t half = std::max<std::size_t>(1, positions.size() * std::size_t(first));
  StageProgress progress(control, Stage::ambient_occlusion, 2 * half);
  const Setup setup = make_setup(scene, options, first, options.seed);
  std::vector<Estimate> estimates(positions.size());
  trace(scene.handle(), setup, positions, normals, {}, estimates, progress, 1.0, control.threads);
  control.checkpoint();

  // Totals first * 2^m for m >= 1, up to the cap; each vertex that needs more goes to the
  // smallest total its variance asks for (the largest when none is enough).
  std::size_t rays_cast = 0;
  for (const Estimate& e : estimates) rays_cast += std::size_t(e.rays_cast);
  std::vector<int> totals;
  for (long total = 2L * first; total <= options.rays; total *= 2)
    totals.push_back(static_cast<int>(total));
  std::vector<std::vector<std::uint32_t>> members(totals.size());
  const double target_variance = adaptive.standard_error * adaptive.standard_error;
  std::size_t extra_rays = 0;
  for (std::size_t v = 0; v < positions.size(); ++v) {
    const Estimate& e = estimates[v];
    out[v] = clamped(e.mean);
    if (totals.empty()) continue;
    const double spread = std::max(0.0, double(e.mean_square) - double(e.mean) * e.mean);
    const double needed = spread / target_variance;  // rays for the standard error asked
    if (needed <= first) continue;
    std::size_t m = 0;
    while (m + 1 < totals.size() && totals[m] < needed) ++m;
    members[m].push_back(static_cast<std::uint32_t>(v));
    extra_rays += std::size_t(totals[m] - first);
  }
  const double units_per_ray = extra_rays ? double(half) / double(extra_rays) : 0.0;
  for (std::size_t m = 0; m < totals.size(); ++m) {
    if (members[m].empty()) continue;
    const int more = totals[m] - first;
    const Setup second = make_setup(scene, options, more, second_pass_seed(options.seed));
    std::vector<Estimate> added(members[m].size());
    trace(scene.handle(), second, positions, normals, members[m], added, progress, units_per_ray,
          control.threads);
    for (std::size_t i = 0; i < members[m].size(); ++i) {
      const std::uint32_t v = members[m][i];
      rays_cast += std::size_t(added[i].rays_cast);
      out[v] = clamped((float(first) * estimates[v].mean + float(more) * added[i].mean) /
                       float(totals[m]));
    }
  }
  control.checkpoint();
  progress.finish();
  return rays_cast;
}

}  // namespace

std::vector<float> ambient_occlusion(const RayScene& scene, std::span<const Vec3f> positions,
                                     std::span<const Vec3f> normals, const AoOptions& options,
                                     const RunControl& control) {
  return trace_occlusion(scene, positions, normals, options, control).accessibility;
}

Occlusion trace_occlusion(const RayScene& scene, std::span<const Vec3f> positions,
                          std::span<const Vec3f> normals, const AoOptions& options,
                          const RunControl& control) {
  if (normals.size() != positions.size()) {
    throw Error("ambient_occlusion: " + std::to_string(normals.size()) + " normals for " +
                std::to_string(positions.size()) + " vertices");
  }
  Occlusion result{std::vector<float>(positions.size(), 1.0f), 0};
  std::vector<float>& out = result.accessibility;
  if (options.adaptive) {
    check_adaptive(options);
    if (scene.handle() && !positions.empty()) {
      result.rays_cast = adaptive_occlusion(scene, positions, normals, options, control, out);
    } else {
      make_setup(scene, options);  // the common options' checks
    }
    return result;
  }
  const Setup setup = make_setup(scene, options);
  StageProgress progress(control, Stage::ambient_occlusion,
                         positions.size() * static_cast<std::size_t>(options.rays));
  if (scene.handle() && !positions.empty()) {
    std::vector<Estimate> estimates(positions.size());
    trace(scene.handle(), setup, positions, normals, {}, estimates, progress, 1.0, control.threads);
    for (std::size_t v = 0; v < out.size(); ++v) {
      out[v] = clamped(estimates[v].mean);
      result.rays_cast += std::size_t(estimates[v].rays_cast);
    }
  }
  control.checkpoint();
  progress.finish();
  return result;
}

std::vector<AoRay> ambient_occlusion_rays(const RayScene& scene, const Vec3f& position,
                                          const Vec3f& normal, std::size_t index,
                                          const AoOptions& options) {
  const int rays_listed = options.adaptive ? options.adaptive->first_rays : options.rays;
  const Setup setup = make_setup(scene, options, rays_listed, options.seed);
  std::vector<AoRay> rays;
  const auto collect = [&](const auto& bundle) {
    for (int j = 0; j < bundle.rays; ++j) {
      Vec3f d;
      const float w = bundle.direction(j, d);
      if (w > 0.0f)
        rays.push_back({bundle.origin, d, bundle.tnear, bundle.tfar, w / bundle.normaliser});
    }
  };
  switch (setup.model) {
    case Lighting::Model::uniform:
      with_bundle<Lighting::Model::uniform>(setup, index, position, normal, collect);
      break;
    case Lighting::Model::top:
      with_bundle<Lighting::Model::top>(setup, index, position, normal, collect);
      break;
    case Lighting::Model::mixed:
      with_bundle<Lighting::Model::mixed>(setup, index, position, normal, collect);
      break;
    case Lighting::Model::directional:
      with_bundle<Lighting::Model::directional>(setup, index, position, normal, collect);
      break;
  }
  return rays;
}

}  // namespace countershade
