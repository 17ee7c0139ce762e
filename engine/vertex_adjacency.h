#pragma once
// Compact vertex-to-vertex adjacency (CSR) built straight from the triangle list, so that
// non-manifold scans (complex edges, fins, bow-ties) still have neighbours for diffusion.

#include <cstdint>
#include <span>
#include <vector>

#include "engine/mesh.h"

namespace countershade {

struct VertexAdjacency {
  std::vector<std::uint32_t> offsets;    // vertex_count + 1 entries
  std::vector<std::uint32_t> neighbors;  // sorted, unique per vertex, never the vertex itself

  std::size_t vertex_count() const { return offsets.empty() ? 0 : offsets.size() - 1; }
  std::span<const std::uint32_t> neighbors_of(std::uint32_t v) const {
    return {neighbors.data() + offsets[v], neighbors.data() + offsets[v + 1]};
  }
};

VertexAdjacency build_vertex_adjacency(std::size_t vertex_count, std::span<const Triangle> triangles);

}  // namespace countershade
