#pragma once
// Cleaning a scan for processing: drops degenerate and duplicate faces and unreferenced
// vertices (keeping the order of the remaining vertices, so results map back onto the scan),
// computes vertex normals and the vertex adjacency, and reports what it found. Faces that a
// halfedge structure (OpenMesh) refuses -- complex edges -- are counted, never dropped.
//
// OpenMesh is only asked about the connected components that have a complex edge (more
// than two faces, or two faces running the same way along it) or a vertex whose faces form
// more than one fan: a component that is an oriented manifold is accepted whole in any face
// order, and building a halfedge mesh of a clean million-vertex scan would cost more than
// all the rest of this step together.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "engine/base/mesh.h"
#include "engine/base/run_control.h"
#include "engine/geometry/vertex_adjacency.h"
#include "engine/geometry/vertex_normals.h"  // NormalWeighting

namespace countershade {

struct PrepareReport {
  std::size_t input_vertices = 0, input_triangles = 0;
  std::size_t degenerate_faces_removed = 0;  // repeated index, zero area or non-finite
  std::size_t duplicate_faces_removed = 0;   // same vertex set as an earlier face
  std::size_t unreferenced_vertices_removed = 0;
  std::size_t non_manifold_faces = 0;  // refused by OpenMesh (complex edges), kept
  std::size_t boundary_edges = 0;
  std::size_t non_manifold_edges = 0;  // edges with more than two faces
  std::size_t connected_components = 0;
};

struct PreparedMesh {
  TriangleMesh mesh;                         // cleaned, still in input units
  std::vector<std::uint32_t> source_vertex;  // index in the input mesh of each kept vertex
  std::vector<Vec3f> normals;                // unit, one per vertex (zero only if isolated)
  VertexAdjacency adjacency;
  PrepareReport report;
};

/// Throws Error when no valid face is left (the message says why the faces were removed).
PreparedMesh prepare_mesh(TriangleMesh mesh, const RunControl& control = {},
                          NormalWeighting weighting = NormalWeighting::angle);

}  // namespace countershade
