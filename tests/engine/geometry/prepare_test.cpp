#include "engine/geometry/prepare.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "engine/base/errors.h"
#include "engine/geometry/vertex_normals.h"
#include "support/geometry_meshes.h"
#include "support/test_meshes.h"

namespace countershade {
namespace {

using ::testing::ElementsAre;

// Vertices 0, 1, 2, 4 carry the two good faces; 3 is never used, 5 lies on the segment
// 0-1 (its face has zero area), and 6 is not finite.
TriangleMesh messy_mesh() {
  TriangleMesh m;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {5, 5, 5}, {0, 1, 0}, {0.5f, 0, 0}, {nan, 0, 0}};
  m.colors = {{0.0f, 0, 0}, {0.1f, 0, 0}, {0.2f, 0, 0}, {0.3f, 0, 0},
              {0.4f, 0, 0}, {0.5f, 0, 0}, {0.6f, 0, 0}};
  m.triangles = {
      {0, 1, 2},  // kept
      {0, 0, 1},  // repeated index
      {2, 1, 0},  // duplicate of face 0, other winding
      {0, 5, 1},  // zero area
      {0, 2, 4},  // kept
      {1, 2, 0},  // duplicate of face 0, rotated
      {0, 1, 6},  // non-finite
      {4, 0, 2},  // duplicate of face 4
  };
  return m;
}

TEST(Prepare, RemovesDegenerateDuplicateFacesAndUnreferencedVerticesKeepingOrder) {
  const PreparedMesh p = prepare_mesh(messy_mesh());
  const PrepareReport& r = p.report;
  EXPECT_EQ(r.input_vertices, 7u);
  EXPECT_EQ(r.input_triangles, 8u);
  EXPECT_EQ(r.degenerate_faces_removed, 3u);
  EXPECT_EQ(r.duplicate_faces_removed, 3u);
  EXPECT_EQ(r.unreferenced_vertices_removed, 3u);  // 3, 5 (zero-area face only), 6 (NaN)
  EXPECT_THAT(p.source_vertex, ElementsAre(0, 1, 2, 4));
  ASSERT_EQ(p.mesh.vertex_count(), 4u);
  EXPECT_EQ(p.mesh.positions[3], (Vec3f{0, 1, 0}));
  EXPECT_THAT(p.mesh.triangles, ElementsAre(Triangle{0, 1, 2}, Triangle{0, 2, 3}));
  ASSERT_EQ(p.mesh.colors.size(), 4u);
  EXPECT_FLOAT_EQ(p.mesh.colors[3].r, 0.4f);  // colours follow their vertices
  EXPECT_EQ(r.boundary_edges, 4u);
  EXPECT_EQ(r.non_manifold_edges, 0u);
  EXPECT_EQ(r.non_manifold_faces, 0u);
  EXPECT_EQ(r.connected_components, 1u);
  EXPECT_EQ(p.adjacency.vertex_count(), 4u);
  ASSERT_EQ(p.normals.size(), 4u);
  for (const Vec3f& n : p.normals) EXPECT_NEAR(n.z, 1.0f, 1e-6f);
}

TEST(Prepare, CleanMeshPassesUnchanged) {
  const TriangleMesh sphere = testing::make_icosphere(3.0, 3);
  const PreparedMesh p = prepare_mesh(sphere);
  EXPECT_EQ(p.mesh.positions, sphere.positions);
  EXPECT_EQ(p.mesh.triangles, sphere.triangles);
  EXPECT_EQ(p.report.degenerate_faces_removed + p.report.duplicate_faces_removed +
                p.report.unreferenced_vertices_removed + p.report.non_manifold_faces +
                p.report.boundary_edges + p.report.non_manifold_edges,
            0u);
  EXPECT_EQ(p.report.connected_components, 1u);
}

TEST(Prepare, ThreeFacesOnOneEdgeCountsTheRefusedFaceAndKeepsIt) {
  TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0.5f, 1, 0}, {0.5f, -1, 0}, {0.5f, 0, 1}};
  m.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};  // the third reuses halfedge 0 -> 1
  const PreparedMesh p = prepare_mesh(m);
  EXPECT_EQ(p.report.non_manifold_faces, 1u);
  EXPECT_EQ(p.report.non_manifold_edges, 1u);
  EXPECT_EQ(p.report.boundary_edges, 6u);
  EXPECT_EQ(p.mesh.triangle_count(), 3u);  // never lost
  EXPECT_EQ(p.adjacency.neighbors_of(4).size(), 2u);
  EXPECT_EQ(p.adjacency.neighbors_of(0).size(), 4u);
}

TEST(Prepare, FlippedNeighbourIsRefusedByHalfedgeStructure) {
  // Two faces on edge (0, 1) with the same winding along it: a complex edge for OpenMesh.
  TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0.5f, 1, 0}, {0.5f, -1, 0}};
  m.triangles = {{0, 1, 2}, {0, 1, 3}};
  const PreparedMesh p = prepare_mesh(m);
  EXPECT_EQ(p.report.non_manifold_faces, 1u);
  EXPECT_EQ(p.report.non_manifold_edges, 0u);
  EXPECT_EQ(p.mesh.triangle_count(), 2u);
}

TEST(Prepare, FaceAtAClosedFanIsRefusedAsAComplexVertex) {
  // The centre of a 2 x 2 grid is surrounded by its faces; one more face at it, added last,
  // finds it no longer on a boundary.
  TriangleMesh m = testing::make_plane(2.0, 2);
  m.positions.push_back({0.5f, 0.5f, 1});
  m.positions.push_back({-0.5f, 0.5f, 1});
  m.triangles.push_back({4, 9, 10});
  const PreparedMesh p = prepare_mesh(m);
  EXPECT_EQ(p.report.non_manifold_faces, 1u);
  EXPECT_EQ(p.report.non_manifold_edges, 0u);
  EXPECT_EQ(p.mesh.triangle_count(), 9u);
}

TEST(Prepare, BowTieIsAcceptedByTheHalfedgeStructure) {
  // Two triangles sharing only vertex 0: a split fan, but both faces fit a halfedge mesh.
  TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {-1, 0, 0}, {-1, -1, 0}};
  m.triangles = {{0, 1, 2}, {0, 3, 4}};
  const PreparedMesh p = prepare_mesh(m);
  EXPECT_EQ(p.report.non_manifold_faces, 0u);
  EXPECT_EQ(p.report.connected_components, 1u);
}

TEST(Prepare, ShuffledManifoldHasNoRefusals) {
  TriangleMesh m = testing::make_icosphere(1.0, 3);
  // A fixed scramble of the face order: halfedge insertion order must not matter.
  for (std::size_t i = m.triangles.size() - 1; i > 0; --i)
    std::swap(m.triangles[i], m.triangles[(i * 7919u + 13u) % (i + 1)]);
  EXPECT_EQ(prepare_mesh(m).report.non_manifold_faces, 0u);
}

TEST(Prepare, CountsComponentsAndBoundaries) {
  TriangleMesh a = testing::make_box(1, 1, 1, 2);
  const TriangleMesh b = testing::make_plane(1.0, 3);
  const auto offset = static_cast<std::uint32_t>(a.vertex_count());
  for (const Vec3f& p : b.positions) a.positions.push_back(p + Vec3f{5, 0, 0});
  for (const Triangle& t : b.triangles)
    a.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  const PreparedMesh p = prepare_mesh(a);
  EXPECT_EQ(p.report.connected_components, 2u);
  EXPECT_EQ(p.report.boundary_edges, 12u);
}

TEST(Prepare, NothingLeftThrowsAndSaysWhy) {
  TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  m.triangles = {{0, 1, 2}, {0, 0, 1}};
  try {
    prepare_mesh(m);
    FAIL() << "expected InvalidMeshError";
  } catch (const InvalidMeshError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("zero area"));
  }
  EXPECT_THROW(prepare_mesh(TriangleMesh{}), InvalidMeshError);
}

TEST(Prepare, ReportsProgressAndHonoursCancellation) {
  std::vector<double> fractions;
  RunControl control;
  control.on_progress = [&](Stage stage, double f) {
    EXPECT_EQ(stage, Stage::prepare);
    fractions.push_back(f);
  };
  prepare_mesh(testing::make_icosphere(1.0, 2), control);
  ASSERT_FALSE(fractions.empty());
  EXPECT_DOUBLE_EQ(fractions.back(), 1.0);

  EXPECT_THROW(prepare_mesh(testing::make_icosphere(1.0, 2), testing::cancelled_control()),
               Canceled);
}

TEST(VertexNormals, SphereNormalsPointOutwardForBothWeightings) {
  const TriangleMesh sphere = testing::make_icosphere(2.0, 3);
  for (const NormalWeighting w : {NormalWeighting::angle, NormalWeighting::area}) {
    const std::vector<Vec3f> n = vertex_normals(sphere, w);
    for (std::size_t v = 0; v < n.size(); ++v) {
      EXPECT_NEAR(norm(n[v]), 1.0f, 1e-5f);
      EXPECT_GT(dot(n[v], normalized(sphere.positions[v])), 0.999f);
    }
  }
}

TEST(VertexNormals, AngleAndAreaWeightingDifferAsDefined) {
  // A corner shared by a large face in z = 0 (right angle at the vertex) and a small face in
  // x = 0 (also a right angle): angle weighting splits evenly, area weighting leans to +Z.
  TriangleMesh m;
  m.positions = {{0, 0, 0}, {4, 0, 0}, {0, 4, 0}, {0, 0, 1}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}, {0, 4, 3}};
  const Vec3f angle = vertex_normals(m, NormalWeighting::angle)[0];
  const Vec3f area = vertex_normals(m, NormalWeighting::area)[0];
  const float s = std::sqrt(0.5f);
  EXPECT_NEAR(angle.x, s, 1e-6f);
  EXPECT_NEAR(angle.z, s, 1e-6f);
  // Areas 8 and 0.5: normal along (0.5, 0, 8).
  EXPECT_NEAR(area.z / area.x, 16.0f, 1e-4f);
}

}  // namespace
}  // namespace countershade

namespace countershade {
namespace {

TEST(Prepare, StanfordBunnyScan) {
  const std::optional<TriangleMesh> bunny = testing::load_bunny();
  if (!bunny) GTEST_SKIP() << "../shared/meshes/stanford-bunny.obj not found; scan tests skipped";
  const PreparedMesh p = prepare_mesh(*bunny);
  // The scan carries 1113 vertices no face uses; its faces are all valid, one piece with
  // five holes (223 boundary edges), and an oriented manifold.
  EXPECT_EQ(p.report.input_vertices, 35947u);
  EXPECT_EQ(p.report.input_triangles, 69451u);
  EXPECT_EQ(p.report.unreferenced_vertices_removed, 1113u);
  EXPECT_EQ(p.report.degenerate_faces_removed + p.report.duplicate_faces_removed, 0u);
  EXPECT_EQ(p.report.boundary_edges, 223u);
  EXPECT_EQ(p.report.non_manifold_edges + p.report.non_manifold_faces, 0u);
  EXPECT_EQ(p.report.connected_components, 1u);
  ASSERT_EQ(p.source_vertex.size(), p.mesh.vertex_count());
  EXPECT_TRUE(std::is_sorted(p.source_vertex.begin(), p.source_vertex.end()));
  for (std::size_t v = 0; v < p.mesh.vertex_count(); v += 97)
    EXPECT_EQ(p.mesh.positions[v], bunny->positions[p.source_vertex[v]]);
  for (const Vec3f& n : p.normals) EXPECT_NEAR(norm(n), 1.0f, 1e-5f);
}

}  // namespace
}  // namespace countershade
