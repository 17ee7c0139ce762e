// Gathered per vertex from its faces, so that the loop runs in parallel without write
// conflicts.
#include "engine/geometry/vertex_normals.h"

#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace countershade {

std::vector<Vec3f> vertex_normals(const TriangleMesh& mesh, NormalWeighting weighting) {
  return vertex_normals(mesh, build_vertex_faces(mesh.vertex_count(), mesh.triangles), weighting);
}

std::vector<Vec3f> vertex_normals(const TriangleMesh& mesh, const VertexFaces& around,
                                  NormalWeighting weighting) {
  std::vector<Vec3f> normals(mesh.vertex_count());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, mesh.vertex_count(), 2048),
                    [&](const auto& range) {
                      for (std::size_t v = range.begin(); v != range.end(); ++v) {
                        const auto vertex = static_cast<std::uint32_t>(v);
                        const Vec3d p(mesh.positions[v]);
                        Vec3d sum;
                        for (const std::uint32_t f : around.faces_of(vertex)) {
                          const Triangle& t = mesh.triangles[f];
                          const int k = t[0] == vertex ? 0 : (t[1] == vertex ? 1 : 2);
                          // The two edges leaving this corner, in the face's winding: their cross
                          // product is twice the face area along the face normal, so it is the area
                          // weight already.
                          const Vec3d e1 = Vec3d(mesh.positions[t[(k + 1) % 3]]) - p;
                          const Vec3d e2 = Vec3d(mesh.positions[t[(k + 2) % 3]]) - p;
                          const Vec3d c = cross(e1, e2);
                          const double twice_area = norm(c);
                          if (!(twice_area > 0.0) || !std::isfinite(twice_area)) continue;
                          if (weighting == NormalWeighting::area) {
                            sum += c;
                          } else {
                            const double angle = std::atan2(twice_area, dot(e1, e2));
                            sum += c * (angle / twice_area);
                          }
                        }
                        normals[v] = Vec3f(normalized(sum));
                      }
                    });
  return normals;
}

}  // namespace countershade
