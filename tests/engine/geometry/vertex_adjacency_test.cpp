#include "engine/geometry/vertex_adjacency.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "engine/base/errors.h"
#include "support/geometry_meshes.h"
#include "support/test_meshes.h"

namespace countershade {
namespace {

using ::testing::ElementsAre;

std::vector<std::uint32_t> neighbours(const VertexAdjacency& a, std::uint32_t v) {
  const auto n = a.neighbors_of(v);
  return {n.begin(), n.end()};
}

TEST(VertexAdjacency, SquareOfTwoTriangles) {
  const std::vector<Triangle> faces{{0, 1, 2}, {0, 2, 3}};
  const VertexAdjacency a = build_vertex_adjacency(5, faces);
  ASSERT_EQ(a.vertex_count(), 5u);
  EXPECT_THAT(neighbours(a, 0), ElementsAre(1, 2, 3));
  EXPECT_THAT(neighbours(a, 1), ElementsAre(0, 2));
  EXPECT_THAT(neighbours(a, 2), ElementsAre(0, 1, 3));
  EXPECT_THAT(neighbours(a, 3), ElementsAre(0, 2));
  EXPECT_TRUE(neighbours(a, 4).empty());  // unreferenced vertex: no neighbours
}

TEST(VertexAdjacency, NonManifoldFinAndRepeatedIndex) {
  // Three faces on edge (0, 1), and a face with a repeated index that only adds edge (2, 5).
  const std::vector<Triangle> faces{{0, 1, 2}, {1, 0, 3}, {0, 1, 4}, {2, 2, 5}};
  const VertexAdjacency a = build_vertex_adjacency(6, faces);
  EXPECT_THAT(neighbours(a, 0), ElementsAre(1, 2, 3, 4));
  EXPECT_THAT(neighbours(a, 1), ElementsAre(0, 2, 3, 4));
  EXPECT_THAT(neighbours(a, 2), ElementsAre(0, 1, 5));
  EXPECT_THAT(neighbours(a, 5), ElementsAre(2));
}

TEST(VertexAdjacency, SymmetricSortedAndWithoutSelfOnSphere) {
  const TriangleMesh m = testing::make_icosphere(1.0, 3);
  const VertexAdjacency a = build_vertex_adjacency(m.vertex_count(), m.triangles);
  std::size_t entries = 0;
  for (std::uint32_t v = 0; v < a.vertex_count(); ++v) {
    const auto n = a.neighbors_of(v);
    entries += n.size();
    EXPECT_TRUE(std::is_sorted(n.begin(), n.end()));
    EXPECT_EQ(std::adjacent_find(n.begin(), n.end()), n.end());
    for (const std::uint32_t w : n) {
      EXPECT_NE(w, v);
      const auto back = a.neighbors_of(w);
      EXPECT_TRUE(std::binary_search(back.begin(), back.end(), v));
    }
  }
  // Closed triangle mesh: E = 3F / 2, each edge listed twice.
  EXPECT_EQ(entries, 3 * m.triangle_count());
}

TEST(VertexAdjacency, RejectsIndexOutOfRange) {
  const std::vector<Triangle> faces{{0, 1, 7}};
  EXPECT_THROW(build_vertex_adjacency(3, faces), Error);
}

TEST(VertexFaces, ListsEachFaceUnderItsDistinctVertices) {
  const std::vector<Triangle> faces{{0, 1, 2}, {2, 1, 3}, {3, 3, 0}};
  const VertexFaces vf = build_vertex_faces(4, faces);
  auto of = [&](std::uint32_t v) {
    const auto f = vf.faces_of(v);
    return std::vector<std::uint32_t>(f.begin(), f.end());
  };
  EXPECT_THAT(of(0), ElementsAre(0, 2));
  EXPECT_THAT(of(1), ElementsAre(0, 1));
  EXPECT_THAT(of(2), ElementsAre(0, 1));
  EXPECT_THAT(of(3), ElementsAre(1, 2));
}

TEST(EdgeStatistics, ClosedOpenAndFin) {
  const TriangleMesh box = testing::make_box(1, 2, 3, 2);
  const EdgeStatistics closed = edge_statistics(box.vertex_count(), box.triangles);
  EXPECT_EQ(closed.boundary_edges, 0u);
  EXPECT_EQ(closed.non_manifold_edges, 0u);
  EXPECT_EQ(closed.edges, 3 * box.triangle_count() / 2);

  const TriangleMesh plane = testing::make_plane(1.0, 4);
  EXPECT_EQ(edge_statistics(plane.vertex_count(), plane.triangles).boundary_edges, 16u);

  const std::vector<Triangle> fin{{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
  const EdgeStatistics s = edge_statistics(5, fin);
  EXPECT_EQ(s.edges, 7u);
  EXPECT_EQ(s.boundary_edges, 6u);
  EXPECT_EQ(s.non_manifold_edges, 1u);
  EXPECT_EQ(s.orientation_conflicts, 0u);
}

TEST(MeshTopology, FlagsTheVerticesOfComplexEdges) {
  // Edge (1, 2) has two faces running the same way; edge (0, 1) of the second part has three.
  const std::vector<Triangle> faces{{0, 1, 2}, {3, 1, 2}, {4, 5, 6}, {5, 4, 7}, {4, 5, 8}};
  const MeshTopology t = analyse_topology(9, faces);
  EXPECT_EQ(t.edges.orientation_conflicts, 1u);
  EXPECT_EQ(t.edges.non_manifold_edges, 1u);
  EXPECT_THAT(t.on_complex_edge, ElementsAre(0, 1, 1, 0, 1, 1, 0, 0, 0));
}

TEST(ConnectedComponents, CountsPiecesAndIsolatedVertices) {
  const std::vector<Triangle> faces{{0, 1, 2}, {3, 4, 5}, {4, 5, 6}};
  EXPECT_EQ(connected_components(build_vertex_adjacency(7, faces)), 2u);
  EXPECT_EQ(connected_components(build_vertex_adjacency(8, faces)), 3u);
  EXPECT_THAT(label_components(build_vertex_adjacency(8, faces)).label,
              ElementsAre(0, 0, 0, 1, 1, 1, 1, 2));
}

}  // namespace
}  // namespace countershade
