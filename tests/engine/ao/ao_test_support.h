#pragma once
// Shared set-up of the AO tests: a mesh with its normals and committed ray scene.

#include <cmath>
#include <span>
#include <vector>

#include "engine/ao/ambient_occlusion.h"
#include "engine/ao/ray_scene.h"
#include "support/test_meshes.h"

namespace countershade::testing {

struct AoFixtureMesh {
  explicit AoFixtureMesh(TriangleMesh m, const RaySceneOptions& scene_options = {})
      : mesh(std::move(m)),
        normals(area_weighted_normals(mesh)),
        scene(shared_ray_device(), mesh.positions, mesh.triangles, scene_options) {}

  std::vector<float> ao(const AoOptions& options, const RunControl& control = {}) const {
    return ambient_occlusion(scene, mesh.positions, normals, options, control);
  }
  /// AO of one vertex only (the engine takes any points with normals).
  float ao_at(std::size_t v, const AoOptions& options) const {
    return ambient_occlusion(scene, std::span(&mesh.positions[v], 1), std::span(&normals[v], 1),
                             options)[0];
  }

  TriangleMesh mesh;
  std::vector<Vec3f> normals;
  RayScene scene;
};

inline AoOptions ao_options(int rays, std::uint64_t seed = 1,
                            SampleSequence sequence = SampleSequence::stratified) {
  AoOptions o;
  o.rays = rays;
  o.seed = seed;
  o.sequence = sequence;
  return o;
}

inline double rms_difference(std::span<const float> a, std::span<const float> b) {
  double sum = 0;
  for (std::size_t i = 0; i < a.size(); ++i) sum += (double(a[i]) - b[i]) * (double(a[i]) - b[i]);
  return std::sqrt(sum / static_cast<double>(a.size()));
}

/// Standard deviation of the mean of k independent 0/1 samples of probability p: the noise
/// of plain random AO, which the stratified estimator must not exceed.
inline double binomial_sigma(double p, int k) {
  return std::sqrt(p * (1 - p) / k);
}

}  // namespace countershade::testing
