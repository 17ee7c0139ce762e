#pragma once
// Compact vertex-to-vertex adjacency (CSR) built straight from the triangle list, so that
// non-manifold scans (complex edges, fins, bow-ties) still have neighbours for diffusion.

#include <cstdint>
#include <span>
#include <vector>

#include "engine/base/mesh.h"

namespace countershade {

struct VertexAdjacency {
  std::vector<std::uint32_t> offsets;    // vertex_count + 1 entries
  std::vector<std::uint32_t> neighbors;  // sorted, unique per vertex, never the vertex itself

  std::size_t vertex_count() const { return offsets.empty() ? 0 : offsets.size() - 1; }
  std::span<const std::uint32_t> neighbors_of(std::uint32_t v) const {
    return {neighbors.data() + offsets[v], neighbors.data() + offsets[v + 1]};
  }
};

/// Neighbours of each vertex over the triangles' edges. Triangles with a repeated index add
/// only their distinct edges; indices must be below vertex_count.
VertexAdjacency build_vertex_adjacency(std::size_t vertex_count,
                                       std::span<const Triangle> triangles);

/// Faces around each vertex (CSR), in increasing face order; a face with a repeated index is
/// listed once under each of its distinct vertices.
struct VertexFaces {
  std::vector<std::uint32_t> offsets;  // vertex_count + 1 entries
  std::vector<std::uint32_t> faces;

  std::span<const std::uint32_t> faces_of(std::uint32_t v) const {
    return {faces.data() + offsets[v], faces.data() + offsets[v + 1]};
  }
};

VertexFaces build_vertex_faces(std::size_t vertex_count, std::span<const Triangle> triangles);

/// How many faces meet at each undirected edge, summarised.
struct EdgeStatistics {
  std::size_t edges = 0;                  // distinct undirected edges
  std::size_t boundary_edges = 0;         // exactly one face
  std::size_t non_manifold_edges = 0;     // more than two faces
  std::size_t orientation_conflicts = 0;  // two faces that run the same way along the edge
};

/// The adjacency and the edge statistics from one pass over the faces: each edge is filed
/// once per face under its smaller vertex (a counting sort, no global sort), so the run of a
/// neighbour in a bucket is the edge's face count, and the sorted symmetric CSR is filled
/// from the unique edges in vertex order without sorting its rows.
struct MeshTopology {
  VertexAdjacency adjacency;
  EdgeStatistics edges;
  /// 1 for the vertices of an edge a halfedge structure cannot hold (more than two faces,
  /// or an orientation conflict), else 0.
  std::vector<std::uint8_t> on_complex_edge;
};

MeshTopology analyse_topology(std::size_t vertex_count, std::span<const Triangle> triangles);

EdgeStatistics edge_statistics(std::size_t vertex_count, std::span<const Triangle> triangles);

struct Components {
  std::size_t count = 0;
  std::vector<std::uint32_t> label;  // per vertex, 0 .. count - 1 in order of first vertex
};

/// Connected components of the adjacency graph; a vertex without neighbours is its own one.
Components label_components(const VertexAdjacency& adjacency);
std::size_t connected_components(const VertexAdjacency& adjacency);

}  // namespace countershade
