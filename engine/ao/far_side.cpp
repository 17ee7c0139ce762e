#include "engine/ao/far_side.h"

#include <limits>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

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

}  // namespace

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

std::vector<float> far_side_distances(std::span<const std::optional<RayHit>> far) {
  std::vector<float> distance(far.size(), std::numeric_limits<float>::infinity());
  for (std::size_t v = 0; v < far.size(); ++v)
    if (far[v]) distance[v] = far[v]->distance;
  return distance;
}

std::vector<float> at_far_sides(const TriangleMesh& mesh_mm,
                                std::span<const std::optional<RayHit>> far,
                                std::span<const float> field) {
  if (far.size() != mesh_mm.vertex_count() || field.size() != mesh_mm.vertex_count())
    throw Error("at_far_sides: " + std::to_string(far.size()) + " far sides and " +
                std::to_string(field.size()) + " values for " +
                std::to_string(mesh_mm.vertex_count()) + " vertices");
  std::vector<float> value(far.size(), 0.0f);
  for (std::size_t v = 0; v < far.size(); ++v) {
    if (!far[v]) continue;
    const RayHit& hit = *far[v];
    const Triangle& t = mesh_mm.triangles[hit.triangle];
    value[v] = (1.0f - hit.u - hit.v) * field[t[0]] + hit.u * field[t[1]] + hit.v * field[t[2]];
  }
  return value;
}

}  // namespace countershade
