// Splitting edges to a length: no edge left over the limit, the surface (area, positions on
// the input faces, texture coordinates) unchanged, conforming across a UV seam (no T-junction:
// the boundary is the input's), and the vertex budget respected.
#include "engine/geometry/edge_refinement.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

#include <tbb/task_arena.h>

#include "engine/base/errors.h"

namespace countershade {
namespace {

double area(const TriangleMesh& m) {
  double sum = 0;
  for (const Triangle& t : m.triangles) {
    const Vec3f& a = m.positions[t[0]];
    sum += 0.5 * norm(cross(m.positions[t[1]] - a, m.positions[t[2]] - a));
  }
  return sum;
}

/// Total length of the edges that only one face has.
double boundary_length(const TriangleMesh& m) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> uses;
  for (const Triangle& t : m.triangles)
    for (std::size_t k = 0; k < 3; ++k) {
      const std::uint32_t a = t[k], b = t[(k + 1) % 3];
      ++uses[{std::min(a, b), std::max(a, b)}];
    }
  double length = 0;
  for (const auto& [edge, count] : uses)
    if (count == 1) length += norm(m.positions[edge.first] - m.positions[edge.second]);
  return length;
}

/// Two triangles of a 4 x 1 rectangle (a long diagonal), a UV seam along the diagonal: each
/// triangle has its own chart.
struct SeamedPair {
  TriangleMesh mesh;
  std::vector<std::array<TexCoord, 3>> uv;
  std::vector<std::uint32_t> material{0, 0};
  SeamedPair() {
    mesh.positions = {{0, 0, 0}, {4, 0, 0}, {4, 1, 0}, {0, 1, 0}};
    mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
    // u = x / 8, v = y / 2 in chart 0; chart 1 the same, moved by 0.5 in u.
    uv = {{TexCoord{0, 0}, {0.5f, 0}, {0.5f, 0.5f}}, {TexCoord{0.5f, 0}, {1, 0.5f}, {0.5f, 0.5f}}};
  }
};

TEST(EdgeRefinement, NoEdgeIsLeftOverTheLimitAndTheSurfaceIsUnchanged) {
  const SeamedPair in;
  const RefinedMesh r = refine_edges(in.mesh, in.uv, in.material, {.max_edge = 0.3});
  EXPECT_LE(r.longest_edge, 0.3);
  EXPECT_FALSE(r.budget_reached);
  EXPECT_NEAR(area(r.mesh), 4.0, 1e-4);
  EXPECT_NEAR(boundary_length(r.mesh), 10.0, 1e-4) << "conforming: no T-junction inside";
  ASSERT_EQ(r.blend.size(), r.mesh.vertex_count());
  for (std::size_t v = 0; v < r.blend.size(); ++v) {
    Vec3f p{};
    float total = 0;
    for (std::size_t k = 0; k < 3; ++k) {
      p += in.mesh.positions[r.blend[v].vertex[k]] * r.blend[v].weight[k];
      total += r.blend[v].weight[k];
    }
    EXPECT_NEAR(total, 1.0f, 1e-5f) << v;
    EXPECT_NEAR(norm(p - r.mesh.positions[v]), 0.0f, 1e-5f) << v;
  }
  // Each face's UVs are its chart's map of its corners' positions.
  for (std::size_t t = 0; t < r.mesh.triangle_count(); ++t) {
    const Triangle& f = r.mesh.triangles[t];
    const Vec3f centre =
        (r.mesh.positions[f[0]] + r.mesh.positions[f[1]] + r.mesh.positions[f[2]]) * (1.0f / 3.0f);
    const bool chart1 = centre.y > centre.x / 4.0f;  // above the diagonal
    for (std::size_t k = 0; k < 3; ++k) {
      const Vec3f& p = r.mesh.positions[f[k]];
      const TexCoord uv = r.corner_uv[t][k];
      EXPECT_NEAR(uv.u, p.x / 8.0f + (chart1 ? 0.5f : 0.0f), 1e-5f) << t << " " << k;
      EXPECT_NEAR(uv.v, p.y / 2.0f, 1e-5f) << t << " " << k;
    }
  }
}

TEST(EdgeRefinement, TheInputVerticesComeFirstAndAShortMeshIsLeftAsItIs) {
  const SeamedPair in;
  const RefinedMesh same = refine_edges(in.mesh, in.uv, in.material, {.max_edge = 5.0});
  EXPECT_EQ(same.mesh.positions, in.mesh.positions);
  EXPECT_EQ(same.mesh.triangles, in.mesh.triangles);
  const RefinedMesh r = refine_edges(in.mesh, in.uv, in.material, {.max_edge = 0.5});
  for (std::size_t v = 0; v < in.mesh.vertex_count(); ++v)
    EXPECT_EQ(r.mesh.positions[v], in.mesh.positions[v]);
}

TEST(EdgeRefinement, TheVertexBudgetStopsItBeforeAPassThatWouldExceedIt) {
  const SeamedPair in;
  const RefinedMesh r =
      refine_edges(in.mesh, in.uv, in.material, {.max_edge = 0.01, .max_vertices = 200});
  EXPECT_TRUE(r.budget_reached);
  EXPECT_LE(r.mesh.vertex_count(), 200u);
  EXPECT_GT(r.longest_edge, 0.01);
  EXPECT_NEAR(area(r.mesh), 4.0, 1e-4);
}

TEST(EdgeRefinement, InterpolateBlendsTheInputField) {
  const SeamedPair in;
  const RefinedMesh r = refine_edges(in.mesh, in.uv, in.material, {.max_edge = 0.7});
  const std::vector<float> x{0, 4, 4, 0};  // a linear field is reproduced exactly
  const std::vector<float> at = interpolate(r.blend, x);
  for (std::size_t v = 0; v < at.size(); ++v) EXPECT_NEAR(at[v], r.mesh.positions[v].x, 1e-5f);
}

TEST(EdgeRefinement, EachMidpointNamesTheEdgeItSplitAndPassesComeInOrder) {
  const SeamedPair in;
  const RefinedMesh r = refine_edges(in.mesh, in.uv, in.material, {.max_edge = 0.3});
  const std::size_t inputs = in.mesh.vertex_count();
  ASSERT_EQ(r.parents.size(), r.mesh.vertex_count() - inputs);
  ASSERT_FALSE(r.pass_end.empty());
  EXPECT_EQ(r.pass_end.back(), r.mesh.vertex_count());
  EXPECT_TRUE(std::is_sorted(r.pass_end.begin(), r.pass_end.end()));
  std::size_t pass_begin = inputs;
  for (const std::size_t pass_end : r.pass_end) {
    for (std::size_t v = pass_begin; v < pass_end; ++v) {
      const auto [a, b] = r.parents[v - inputs];
      EXPECT_LT(a, pass_begin) << "a parent comes from an earlier pass";
      EXPECT_LT(b, pass_begin);
      EXPECT_EQ(r.mesh.positions[v], (r.mesh.positions[a] + r.mesh.positions[b]) * 0.5f);
    }
    pass_begin = pass_end;
  }
}

TEST(EdgeRefinement, OneThreadGivesTheSameMeshAsSeveral) {
  const SeamedPair in;
  const auto refine = [&](int threads) {
    tbb::task_arena arena(threads);
    return arena.execute(
        [&] { return refine_edges(in.mesh, in.uv, in.material, {.max_edge = 0.02}); });
  };
  const RefinedMesh one = refine(1), several = refine(4);
  EXPECT_GT(one.mesh.triangle_count(), 20000u) << "more faces than one thread's share";
  EXPECT_EQ(one.mesh.positions, several.mesh.positions);
  EXPECT_EQ(one.mesh.triangles, several.mesh.triangles);
}

TEST(EdgeRefinement, MismatchedSizesAndABadLimitAreRefused) {
  const SeamedPair in;
  EXPECT_THROW(refine_edges(in.mesh, std::span(in.uv).first(1), in.material, {}), Error);
  EXPECT_THROW(refine_edges(in.mesh, in.uv, in.material, {.max_edge = 0}), Error);
}

}  // namespace
}  // namespace countershade
