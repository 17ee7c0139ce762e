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
  int rays;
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
  float tnear;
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
      ray.tfar[l] = std::numeric_limits<float>::infinity();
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
      ray[n] = make_occlusion_ray(origin, d, tnear, std::numeric_limits<float>::infinity(),
                                  static_cast<unsigned>(j));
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
    visit(mixed(Bundle<M, RandomSource>{origin, offset, n, axis, RandomSource{hash, setup.max_sin},
                                        setup.rays, normaliser},
                expected_cosines));
    return true;
  }
  const LatticeShift s = setup.lattice.shift(hash);
  const LatticeSource source{
      setup.lattice.radius(s.sub_stratum), setup.lattice.height(s.sub_stratum),
      setup.lattice.azimuth_cos() + s.azimuth_base, setup.lattice.azimuth_sin() + s.azimuth_base};
  const float cosines = setup.lattice.height_sum(s.sub_stratum);
  const float normaliser = M == Lighting::Model::top ? cosines : rays;
  visit(mixed(Bundle<M, LatticeSource>{origin, offset, n, rotated(axis, s.cos_turn, s.sin_turn),
                                       source, setup.rays, normaliser},
              cosines));
  return true;
}

// Accessibility of one vertex: the visible weight of its bundle divided by the normaliser
// (see the header for the estimators). Rays go to Embree as one stream per block of the bundle
// (rtcOccluded1M, which sorts them by octant into coherent groups) or as packets of 16.
template <Lighting::Model M>
float vertex_value(RTCScene scene, const Setup& setup, std::size_t v, const Vec3f& p,
                   const Vec3f& normal) {
  float value = 1.0f;
  with_bundle<M>(setup, v, p, normal, [&](const auto& bundle) {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    float lit = 0.0f;
    if (setup.tracing == AoOptions::Tracing::stream) {
      alignas(64) RTCRay rays[kStreamBlock];
      float weight[kStreamBlock];
      for (int base = 0; base < bundle.rays; base += kStreamBlock) {
        const int n = bundle.fill(base, std::min(base + kStreamBlock, bundle.rays), rays, weight);
        rtcOccluded1M(scene, &context, rays, static_cast<unsigned>(n), sizeof(RTCRay));
        // A hit sets tfar to -inf.
        for (int i = 0; i < n; ++i) lit += rays[i].tfar >= 0.0f ? weight[i] : 0.0f;
      }
    } else {
      alignas(64) RTCRay16 ray;
      alignas(64) int valid[kPacket];
      float weight[kPacket];
      bundle.start(ray);
      for (int base = 0; base < bundle.rays; base += kPacket) {
        if (bundle.fill(base, ray, valid, weight) == 0) continue;
        rtcOccluded16(valid, scene, &context, &ray);
        // Inactive lanes keep tfar = +inf and weigh nothing.
        for (int l = 0; l < kPacket; ++l) lit += ray.tfar[l] >= 0.0f ? weight[l] : 0.0f;
      }
    }
    value = std::clamp(lit / bundle.normaliser, 0.0f, 1.0f);
  });
  return value;
}

template <Lighting::Model M>
void run(RTCScene scene, const Setup& setup, std::span<const Vec3f> positions,
         std::span<const Vec3f> normals, std::span<float> out, StageProgress& progress,
         int threads) {
  const auto rays = static_cast<std::size_t>(setup.rays);
  // With no budget of its own the run stays in the caller's arena (and the caller's limit).
  with_thread_budget(threads, [&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, positions.size(), 64),
                      [&](const tbb::blocked_range<std::size_t>& range) {
                        const FlushDenormals flush;
                        std::size_t pending = 0;
                        for (std::size_t v = range.begin(); v != range.end(); ++v) {
                          out[v] = vertex_value<M>(scene, setup, v, positions[v], normals[v]);
                          pending += rays;
                          if (pending >= kRaysPerCheck) {
                            progress.advance(pending);
                            pending = 0;
                          }
                        }
                        if (pending > 0) progress.advance(pending);
                      });
  });
}

// Checks the options and tabulates what every vertex of a run shares.
Setup make_setup(const RayScene& scene, const AoOptions& options) {
  if (options.rays < 1) {
    throw Error("ambient_occlusion: rays must be at least 1, got " + std::to_string(options.rays));
  }
  if (!(options.offset_fraction >= 0.0)) {
    throw Error("ambient_occlusion: offset_fraction must be non-negative");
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
               LatticeDirections(options.rays, max_sin),
               frame_around(light_dir),
               max_sin,
               static_cast<float>(light.top_share),
               options.seed,
               static_cast<float>(options.offset_fraction * scene.extent()),
               options.rays};
}

}  // namespace

std::vector<float> ambient_occlusion(const RayScene& scene, std::span<const Vec3f> positions,
                                     std::span<const Vec3f> normals, const AoOptions& options,
                                     const RunControl& control) {
  if (normals.size() != positions.size()) {
    throw Error("ambient_occlusion: " + std::to_string(normals.size()) + " normals for " +
                std::to_string(positions.size()) + " vertices");
  }
  const Setup setup = make_setup(scene, options);
  std::vector<float> out(positions.size(), 1.0f);
  StageProgress progress(control, Stage::ambient_occlusion,
                         positions.size() * static_cast<std::size_t>(options.rays));
  if (scene.handle() && !positions.empty()) {
    switch (setup.model) {
      case Lighting::Model::uniform:
        run<Lighting::Model::uniform>(scene.handle(), setup, positions, normals, out, progress,
                                      control.threads);
        break;
      case Lighting::Model::top:
        run<Lighting::Model::top>(scene.handle(), setup, positions, normals, out, progress,
                                  control.threads);
        break;
      case Lighting::Model::mixed:
        run<Lighting::Model::mixed>(scene.handle(), setup, positions, normals, out, progress,
                                    control.threads);
        break;
      case Lighting::Model::directional:
        run<Lighting::Model::directional>(scene.handle(), setup, positions, normals, out, progress,
                                          control.threads);
        break;
    }
  }
  control.checkpoint();
  progress.finish();
  return out;
}

std::vector<AoRay> ambient_occlusion_rays(const RayScene& scene, const Vec3f& position,
                                          const Vec3f& normal, std::size_t index,
                                          const AoOptions& options) {
  const Setup setup = make_setup(scene, options);
  std::vector<AoRay> rays;
  const auto collect = [&](const auto& bundle) {
    for (int j = 0; j < bundle.rays; ++j) {
      Vec3f d;
      const float w = bundle.direction(j, d);
      if (w > 0.0f) rays.push_back({bundle.origin, d, bundle.tnear, w / bundle.normaliser});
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
