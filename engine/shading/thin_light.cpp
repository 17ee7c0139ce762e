#include "engine/shading/thin_light.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "engine/ao/ray_scene.h"
#include "engine/base/errors.h"

namespace countershade {
namespace {

/// Rays start this far inside the surface, a fraction of the scene's extent (as AO's do), so
/// that the faces around the vertex do not count as its far side.
constexpr double kOffsetFraction = 1e-5;

Vec3f face_normal(const TriangleMesh& mesh, std::uint32_t triangle) {
  const Triangle& t = mesh.triangles[triangle];
  const Vec3f& a = mesh.positions[t[0]];
  return cross(mesh.positions[t[1]] - a, mesh.positions[t[2]] - a);
}

float far_value(const TriangleMesh& mesh, const RayHit& hit, std::span<const float> field) {
  const Triangle& t = mesh.triangles[hit.triangle];
  return (1.0f - hit.u - hit.v) * field[t[0]] + hit.u * field[t[1]] + hit.v * field[t[2]];
}

}  // namespace

double thin_kept(double thickness_mm, double walk_radius_mm, const ThinLightModel& model) {
  if (!(walk_radius_mm > 0)) return 1.0;
  const double t = thickness_mm / walk_radius_mm;
  return 1.0 - model.kept_loss * std::exp(-t / model.kept_length);
}

double thin_through(double thickness_mm, double walk_radius_mm, const ThinLightModel& model) {
  if (!(walk_radius_mm > 0)) return 0.0;
  const double t = thickness_mm / walk_radius_mm;
  return model.through_gain * std::exp(-t / model.through_length);
}

std::vector<std::optional<RayHit>> far_sides(const RayScene& scene, const TriangleMesh& mesh_mm,
                                             std::span<const Vec3f> normals, double max_mm,
                                             const RunControl& control) {
  const std::size_t n = mesh_mm.vertex_count();
  if (normals.size() != n)
    throw Error("far_sides: " + std::to_string(normals.size()) + " normals for " +
                std::to_string(n) + " vertices");
  std::vector<std::optional<RayHit>> far(n);
  const auto offset = static_cast<float>(kOffsetFraction * scene.extent());
  const auto reach = static_cast<float>(max_mm);
  if (!(reach > offset)) return far;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 256),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      control.checkpoint();
                      const FlushDenormals flush;
                      for (std::size_t v = range.begin(); v != range.end(); ++v) {
                        const Vec3f inward = -normals[v];
                        if (!(norm(inward) > 0.5f)) continue;  // an isolated vertex
                        std::optional<RayHit> hit =
                            scene.first_hit(mesh_mm.positions[v], inward, offset, reach);
                        // Leaving a closed part, the ray meets a face turned the same way.
                        if (hit && dot(face_normal(mesh_mm, hit->triangle), inward) > 0)
                          far[v] = hit;
                      }
                    });
  return far;
}

std::vector<float> thin_light(const TriangleMesh& mesh_mm,
                              std::span<const std::optional<RayHit>> far,
                              std::span<const float> blurred, double radius_mm,
                              const ThinLightModel& model) {
  const std::size_t n = mesh_mm.vertex_count();
  if (far.size() != n || blurred.size() != n)
    throw Error("thin_light: " + std::to_string(far.size()) + " far sides and " +
                std::to_string(blurred.size()) + " blurred values for " + std::to_string(n) +
                " vertices");
  std::vector<float> thin(n, 0.0f);
  if (!(radius_mm > 0)) return thin;
  const double walk_radius = radius_mm / model.gaussian_per_walk_radius;
  for (std::size_t v = 0; v < n; ++v) {
    if (!far[v]) continue;
    const double t = far[v]->distance;
    const double value = (thin_kept(t, walk_radius, model) - 1.0) * blurred[v] +
                         thin_through(t, walk_radius, model) * far_value(mesh_mm, *far[v], blurred);
    thin[v] = static_cast<float>(value);
  }
  return thin;
}

std::vector<float> thin_light(const RayScene& scene, const TriangleMesh& mesh_mm,
                              std::span<const Vec3f> normals, std::span<const float> blurred,
                              double radius_mm, const ThinLightModel& model,
                              const RunControl& control) {
  if (!(radius_mm > 0)) return std::vector<float>(mesh_mm.vertex_count(), 0.0f);
  const double max_mm = model.max_thickness * radius_mm / model.gaussian_per_walk_radius;
  return thin_light(mesh_mm, far_sides(scene, mesh_mm, normals, max_mm, control), blurred,
                    radius_mm, model);
}

}  // namespace countershade
