#pragma once
// The cotangent Laplacian of a triangle mesh with lumped (barycentric) vertex areas, stored
// as a symmetric CSR matrix L = D - W over the vertex adjacency.
//
// Edge weight w_ij = (cot a + cot b) / 2 for the angles a, b opposite the edge. Each
// cotangent is clamped to at most cot(1 deg) in magnitude, so slivers and needles cannot
// produce unbounded couplings, and the summed weight is clamped at 0 from below: an edge
// between two obtuse angles (non-Delaunay) gets no coupling instead of a negative one. With
// non-negative weights L is a graph Laplacian, M + tL is a symmetric M-matrix, and the
// implicit heat step obeys the maximum principle (a blurred AO stays in [0, 1]). On
// Delaunay meshes nothing is clamped. Faces of zero area contribute nothing.

#include <cstdint>
#include <span>
#include <vector>

#include "engine/base/mesh.h"
#include "engine/geometry/vertex_adjacency.h"

namespace countershade {

struct CotanLaplacian {
  VertexAdjacency pattern;       // off-diagonal structure: row i holds the neighbours of i
  std::vector<float> weights;    // w_ij >= 0, aligned with pattern.neighbors
  std::vector<double> diagonal;  // D_ii = sum_j w_ij
  std::vector<double> areas;     // lumped vertex areas, one third of the incident faces'

  std::size_t size() const { return diagonal.size(); }
};

/// The largest cotangent magnitude kept: cot(1 degree).
inline constexpr double kCotanBound = 57.28996163075943;

/// adjacency must be build_vertex_adjacency(mesh.vertex_count(), mesh.triangles).
CotanLaplacian build_cotan_laplacian(const TriangleMesh& mesh, const VertexAdjacency& adjacency);

}  // namespace countershade
