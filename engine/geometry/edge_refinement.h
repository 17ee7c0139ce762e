#pragma once
// Splitting a textured mesh's edges until none is longer than a given length, so that a field
// sampled at its vertices resolves detail at that length. Conforming: an edge is split at its
// midpoint in every face that shares it (one new vertex, keyed by the edge's two vertices), so
// the refined mesh stays welded wherever the input was, across UV seams included; each face's
// new corners take the midpoint of that face's own corner UVs. Each pass splits every edge
// longer than the limit once (a face with one, two or three such edges becomes two, three or
// four), until none is left or the next pass would pass the vertex budget.
//
// Every refined vertex lies on the input surface: it is a convex combination of at most three
// input vertices (those of the input triangle it lies in), given with it, so that per-vertex
// fields (normals, blurred shading) can be interpolated to it.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "engine/base/mesh.h"
#include "engine/base/run_control.h"
#include "engine/base/textured_mesh.h"

namespace countershade {

/// A refined vertex as weights of input vertices (unused slots weigh 0 and name vertex 0).
struct VertexBlend {
  std::array<std::uint32_t, 3> vertex{};
  std::array<float, 3> weight{};
};

struct RefinedMesh {
  TriangleMesh mesh;  // the input's vertices first, in their order, then the midpoints
  std::vector<std::array<TexCoord, 3>> corner_uv;  // one per triangle
  std::vector<std::uint32_t> face_material;        // one per triangle
  std::vector<VertexBlend> blend;                  // one per vertex of mesh
  /// Per vertex after the input's, the two ends of the edge it split (both of lower index);
  /// and the vertex count after each pass, so that pass k added [pass_end[k-1], pass_end[k]).
  std::vector<std::array<std::uint32_t, 2>> parents;
  std::vector<std::size_t> pass_end;
  double longest_edge = 0;      // after refinement, in the mesh's units
  bool budget_reached = false;  // stopped by max_vertices with edges still over the limit
};

struct RefineOptions {
  double max_edge = 0.1;               // in the mesh's units (mm for a placed mesh)
  std::size_t max_vertices = 4000000;  // a pass that would exceed it is not made
};

/// mesh with one corner_uv and face_material per triangle. Throws Error on mismatched sizes or
/// a non-positive max_edge, Canceled between the steps of a pass. Parallel; the result (the
/// order of vertices and faces included) does not depend on the thread count: each pass adds
/// its midpoints in the order of their edges' keys.
RefinedMesh refine_edges(const TriangleMesh& mesh,
                         std::span<const std::array<TexCoord, 3>> corner_uv,
                         std::span<const std::uint32_t> face_material, const RefineOptions& options,
                         const RunControl& control = {});

/// The field (one value per input vertex) at each refined vertex.
std::vector<float> interpolate(std::span<const VertexBlend> blend, std::span<const float> field);

/// Blends of a mesh refined twice: outer over the vertices of the first refinement, inner
/// (that refinement's blends) over the input's. interpolate(compose(outer, inner), f) equals
/// interpolate(outer, interpolate(inner, f)) up to float rounding.
std::vector<VertexBlend> compose(std::span<const VertexBlend> outer,
                                 std::span<const VertexBlend> inner);

}  // namespace countershade
