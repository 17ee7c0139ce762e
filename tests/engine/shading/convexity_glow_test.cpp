#include "engine/shading/convexity_glow.h"

#include <cmath>

#include <gtest/gtest.h>

#include "engine/base/errors.h"
#include "tests/support/test_meshes.h"

namespace countershade {
namespace {

TEST(ConvexityGlow, FlatPlaneHasNone) {
  // Heat blur moves a plane's positions only within the plane: no height, no glow.
  const TriangleMesh plane = testing::make_plane(10.0, 30);
  const HeatDiffusion heat(plane);
  const std::vector<float> glow =
      convexity_glow(plane, testing::area_weighted_normals(plane), heat, 0.5);
  for (const float g : glow) EXPECT_NEAR(g, 0.0f, 1e-5f);
}

TEST(ConvexityGlow, SphereMatchesTheCoordinateEigenmodes) {
  // On a sphere of radius rho the coordinates are Laplace-Beltrami eigenfunctions of eigenvalue
  // 2 / rho^2, so the scheme damps each by damping_factor: S[p] = p (w f1 + (1 - w) f2) and the
  // height along the outward normal is rho (1 - w f1 - (1 - w) f2), the same at every vertex.
  const double rho = 2.0, radius_mm = 0.4;
  const TriangleMesh sphere = testing::make_icosphere(rho, 4);
  const HeatDiffusion heat(sphere);
  const GlowModel model;
  const std::vector<float> glow =
      convexity_glow(sphere, testing::area_weighted_normals(sphere), heat, radius_mm, model);
  const double walk = radius_mm / model.gaussian_per_walk_radius;
  const double lambda = 2.0 / (rho * rho);
  const double f1 = HeatDiffusion::damping_factor(lambda, model.fine_sigma * walk);
  const double f2 = HeatDiffusion::damping_factor(lambda, model.coarse_sigma * walk);
  const double height = rho * (1.0 - model.fine_weight * f1 - (1.0 - model.fine_weight) * f2);
  const double expected = model.gain / walk * height;
  ASSERT_GT(expected, 0.05);  // a sphere of about one walk radius glows clearly
  for (const float g : glow) EXPECT_NEAR(g, expected, 0.03 * expected);
}

TEST(ConvexityGlow, CrestsBrightenAndTroughsDarken) {
  // A plate corrugated as z = A sin(2 pi x / L): glow in phase with the height, antisymmetric.
  TriangleMesh plate = testing::make_plane(12.0, 96);
  const double length = 2.0, amplitude = 0.1;
  for (auto& p : plate.positions)
    p.z = static_cast<float>(amplitude * std::sin(2 * M_PI * p.x / length));
  const HeatDiffusion heat(plate);
  const std::vector<float> glow =
      convexity_glow(plate, testing::area_weighted_normals(plate), heat, 0.25);
  const std::size_t crest = testing::nearest_vertex(plate, {0.5f, 0.0f, 0.1f});
  const std::size_t trough = testing::nearest_vertex(plate, {-0.5f, 0.0f, -0.1f});
  EXPECT_GT(glow[crest], 0.02f);
  EXPECT_NEAR(glow[trough], -glow[crest], 0.1 * glow[crest]);
}

TEST(ConvexityGlow, ClampsSpikesAndChecksItsInput) {
  TriangleMesh plate = testing::make_plane(4.0, 20);
  const std::size_t centre = testing::nearest_vertex(plate, {0, 0, 0});
  plate.positions[centre].z = 3.0f;  // a spike far taller than the walk radius
  const HeatDiffusion heat(plate);
  const std::vector<Vec3f> normals = testing::area_weighted_normals(plate);
  const std::vector<float> glow = convexity_glow(plate, normals, heat, 0.25);
  for (const float g : glow) {
    EXPECT_LE(g, 1.0f);
    EXPECT_GE(g, -0.5f);
  }
  EXPECT_THROW(convexity_glow(plate, std::span(normals).first(3), heat, 0.25), Error);
  EXPECT_EQ(print_shading(std::vector<float>{0.5f, 0.8f}, std::vector<float>{0.2f, -0.5f}),
            (std::vector<float>{0.6f, 0.4f}));
  EXPECT_EQ(print_shading(std::vector<float>{0.5f}, {}), std::vector<float>{0.5f});
  // The thin light adds, and the sum never goes below 0.
  const std::vector<float> thin =
      print_shading(std::vector<float>{0.5f, 0.8f}, std::vector<float>{0.2f, -0.5f},
                    std::vector<float>{0.25f, -1.0f});
  EXPECT_NEAR(thin[0], 0.85f, 1e-6f);
  EXPECT_EQ(thin[1], 0.0f);
  EXPECT_THROW(print_shading(std::vector<float>{0.5f}, {}, std::vector<float>{0.1f, 0.2f}), Error);
}

}  // namespace
}  // namespace countershade
