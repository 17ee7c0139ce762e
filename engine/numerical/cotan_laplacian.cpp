#include "engine/numerical/cotan_laplacian.h"

#include <algorithm>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "engine/base/errors.h"

namespace countershade {
namespace {

/// Cotangent of the angle at corner c of a face, from the face's own vertex order, so that
/// every row touching the face computes bit-identical values.
double corner_cot(const Vec3d (&p)[3], int c, double twice_area) {
  const double cot = dot(p[(c + 1) % 3] - p[c], p[(c + 2) % 3] - p[c]) / twice_area;
  return std::clamp(cot, -kCotanBound, kCotanBound);
}

}  // namespace

CotanLaplacian build_cotan_laplacian(const TriangleMesh& mesh, const VertexAdjacency& adjacency) {
  const std::size_t n = mesh.vertex_count();
  if (adjacency.vertex_count() != n)
    throw Error("cotan Laplacian: adjacency has " + std::to_string(adjacency.vertex_count()) +
                " vertices, the mesh " + std::to_string(n));
  const VertexFaces around = build_vertex_faces(n, mesh.triangles);

  CotanLaplacian laplacian;
  laplacian.pattern = adjacency;
  laplacian.weights.assign(adjacency.neighbors.size(), 0.0f);
  laplacian.diagonal.assign(n, 0.0);
  laplacian.areas.assign(n, 0.0);

  // Each row is gathered from the faces around its vertex, so rows fill in parallel without
  // sharing writes. Both rows of an edge evaluate the same expressions on the same faces in
  // the same order, so the matrix comes out exactly symmetric.
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 2048), [&](const auto& range) {
    std::vector<double> row;
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      const auto vi = static_cast<std::uint32_t>(i);
      const auto neighbours = adjacency.neighbors_of(vi);
      row.assign(neighbours.size(), 0.0);
      auto add = [&](std::uint32_t j, double w) {
        const auto it = std::lower_bound(neighbours.begin(), neighbours.end(), j);
        row[static_cast<std::size_t>(it - neighbours.begin())] += w;
      };
      for (const std::uint32_t f : around.faces_of(vi)) {
        const Triangle& t = mesh.triangles[f];
        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
        const int k = t[0] == vi ? 0 : (t[1] == vi ? 1 : 2);
        const Vec3d p[3] = {Vec3d(mesh.positions[t[0]]), Vec3d(mesh.positions[t[1]]),
                            Vec3d(mesh.positions[t[2]])};
        const double twice_area = norm(cross(p[1] - p[0], p[2] - p[0]));
        if (!(twice_area > 0.0) || !std::isfinite(twice_area)) continue;
        // The edge to the next corner is opposite the one after it, and the other way round.
        add(t[(k + 1) % 3], 0.5 * corner_cot(p, (k + 2) % 3, twice_area));
        add(t[(k + 2) % 3], 0.5 * corner_cot(p, (k + 1) % 3, twice_area));
        laplacian.areas[i] += twice_area / 6.0;
      }
      double diagonal = 0.0;
      for (std::size_t e = 0; e < row.size(); ++e) {
        const auto w = static_cast<float>(std::max(row[e], 0.0));
        laplacian.weights[adjacency.offsets[i] + e] = w;
        diagonal += w;
      }
      laplacian.diagonal[i] = diagonal;
    }
  });
  return laplacian;
}

}  // namespace countershade
