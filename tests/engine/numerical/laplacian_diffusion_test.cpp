#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "engine/base/errors.h"
#include "engine/numerical/scattering.h"
#include "support/geometry_meshes.h"
#include "support/test_meshes.h"

namespace countershade {
namespace {

using ::testing::ElementsAre;
using ::testing::FloatEq;

// A unit square split along its diagonal 0-2, plus an isolated vertex 4:
//   neighbours 0: {1, 2, 3}, 1: {0, 2}, 2: {0, 1, 3}, 3: {0, 2}, 4: {}.
VertexAdjacency square_adjacency() {
  const std::vector<Triangle> faces{{0, 1, 2}, {0, 2, 3}};
  return build_vertex_adjacency(5, faces);
}

TEST(LaplacianDiffusion, EquationOneByHand) {
  const VertexAdjacency a = square_adjacency();
  const std::vector<float> f{0, 3, 6, 9, 7};
  // One step: 0 <- (3 + 6 + 9) / 3, 1 <- (0 + 6) / 2, 2 <- (0 + 3 + 9) / 3, 3 <- (0 + 6) / 2.
  EXPECT_THAT(laplacian_diffusion(a, f, 1),
              ElementsAre(FloatEq(6), FloatEq(3), FloatEq(4), FloatEq(3), FloatEq(7)));
  // Two steps, from (6, 3, 4, 3): every vertex reads the previous values only (Jacobi).
  // 0 <- (3 + 4 + 3) / 3, 1 <- (6 + 4) / 2, 2 <- (6 + 3 + 3) / 3, 3 <- (6 + 4) / 2.
  EXPECT_THAT(laplacian_diffusion(a, f, 2),
              ElementsAre(FloatEq(10.0f / 3), FloatEq(5), FloatEq(4), FloatEq(5), FloatEq(7)));
  EXPECT_THAT(laplacian_diffusion(a, f, 0), ElementsAre(0, 3, 6, 9, 7));
}

TEST(LaplacianDiffusion, ConstantFieldIsAFixedPoint) {
  const TriangleMesh meshes[] = {testing::make_bumpy_sphere(5.0, 3, 0.2, 8.0),
                                 testing::make_plane(4.0, 12)};
  for (const TriangleMesh& m : meshes) {
    const VertexAdjacency a = build_vertex_adjacency(m.vertex_count(), m.triangles);
    const std::vector<float> f(m.vertex_count(), 0.625f);
    for (const float v : laplacian_diffusion(a, f, 25)) EXPECT_FLOAT_EQ(v, 0.625f);
  }
}

TEST(LaplacianDiffusion, KeepsTheDegreeWeightedSum) {
  // Sum_i deg_i u_i is invariant under eq. 1 (each value is handed out to its neighbours).
  const TriangleMesh m = testing::make_icosphere(1.0, 3);
  const VertexAdjacency a = build_vertex_adjacency(m.vertex_count(), m.triangles);
  std::vector<float> f(m.vertex_count());
  for (std::size_t v = 0; v < f.size(); ++v) f[v] = m.positions[v].x > 0.3f ? 1.0f : 0.0f;
  auto weighted = [&](const std::vector<float>& u) {
    double s = 0;
    for (std::uint32_t v = 0; v < u.size(); ++v) s += a.neighbors_of(v).size() * double(u[v]);
    return s;
  };
  EXPECT_NEAR(weighted(laplacian_diffusion(a, f, 7)), weighted(f), 1e-6 * weighted(f));
}

TEST(LaplacianDiffusion, ProgressCancellationAndErrors) {
  const VertexAdjacency a = square_adjacency();
  const std::vector<float> f{0, 1, 2, 3, 4};
  std::vector<double> fractions;
  RunControl control;
  control.on_progress = [&](Stage s, double x) {
    EXPECT_EQ(s, Stage::scattering);
    fractions.push_back(x);
  };
  laplacian_diffusion(a, f, 5, control);
  ASSERT_FALSE(fractions.empty());
  EXPECT_DOUBLE_EQ(fractions.back(), 1.0);

  EXPECT_THROW(laplacian_diffusion(a, f, 5, testing::cancelled_control()), Canceled);
  EXPECT_THROW(laplacian_diffusion(a, std::vector<float>{1, 2}, 1), Error);
  EXPECT_THROW(laplacian_diffusion(a, f, -1), ParamError);
}

TEST(SimulateScattering, DispatchesOnTheModel) {
  const TriangleMesh m = testing::make_plane(2.0, 4);
  const VertexAdjacency a = build_vertex_adjacency(m.vertex_count(), m.triangles);
  std::vector<float> f(m.vertex_count(), 0.0f);
  f[12] = 1.0f;  // the centre
  ScatteringOptions laplacian;
  laplacian.model = ScatteringOptions::Model::laplacian;
  laplacian.iterations = 3;
  EXPECT_EQ(simulate_scattering(m, a, f, laplacian), laplacian_diffusion(a, f, 3));
  ScatteringOptions heat;
  heat.radius_mm = 0.3;
  EXPECT_EQ(simulate_scattering(m, a, f, heat), HeatDiffusion(m).blur(f, 0.3));
}

}  // namespace
}  // namespace countershade
