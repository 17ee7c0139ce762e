#include "engine/shading/thin_light.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include <gtest/gtest.h>

#include "engine/base/errors.h"
#include "tests/support/test_meshes.h"

namespace countershade {
namespace {

/// Two parallel square sheets, side_mm wide: the top one at z = 0 facing +Z, the bottom one at
/// z = -thickness_mm facing -Z (facing_down false: facing +Z too, a mis-oriented far side).
/// The first (n + 1)^2 vertices are the top sheet's.
TriangleMesh sheets(double side_mm, int n, double thickness_mm, bool facing_down = true) {
  TriangleMesh mesh = testing::make_plane(side_mm, n);
  const TriangleMesh top = mesh;
  const auto offset = static_cast<std::uint32_t>(top.positions.size());
  for (Vec3f p : top.positions) {
    p.z = static_cast<float>(-thickness_mm);
    mesh.positions.push_back(p);
  }
  for (Triangle t : top.triangles) {
    if (facing_down) std::swap(t[1], t[2]);
    mesh.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  }
  return mesh;
}

std::size_t top_count(int n) {
  const std::size_t side = static_cast<std::size_t>(n) + 1;
  return side * side;
}

TEST(ThinLight, FarSideOfASlabIsItsThickness) {
  for (const double thickness : {0.05, 0.4, 3.0}) {
    const TriangleMesh mesh = sheets(10.0, 10, thickness);
    const RayScene scene(shared_ray_device(), mesh.positions, mesh.triangles);
    const std::vector<std::optional<RayHit>> far =
        far_sides(scene, mesh, testing::area_weighted_normals(mesh), 10.0);
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
      // A ray along the sheets' rim may slip past the far sheet's edge.
      const Vec3f& p = mesh.positions[v];
      if (std::max(std::abs(p.x), std::abs(p.y)) > 4.9f) continue;
      ASSERT_TRUE(far[v]) << "vertex " << v << ", thickness " << thickness;
      EXPECT_NEAR(far[v]->distance, thickness, 1e-5 + 1e-5 * thickness);
      // The hit is on the other sheet.
      const bool from_top = v < top_count(10);
      EXPECT_EQ(far[v]->triangle >= mesh.triangles.size() / 2, from_top) << v;
    }
  }
}

TEST(ThinLight, ThickOrOpenPartsHaveNone) {
  // A sphere of 20 mm radius, followed to 8 R = 8 mm: every ray stops short of the far side.
  const double radius_mm = 0.246;  // R = 1 mm
  const TriangleMesh sphere = testing::make_icosphere(20.0, 3);
  const RayScene scene(shared_ray_device(), sphere.positions, sphere.triangles);
  const std::vector<float> ones(sphere.vertex_count(), 1.0f);
  for (const float value :
       thin_light(scene, sphere, testing::area_weighted_normals(sphere), ones, radius_mm))
    EXPECT_EQ(value, 0.0f);
  // Reaching across it, the far side is the diameter away.
  const std::vector<std::optional<RayHit>> far =
      far_sides(scene, sphere, testing::area_weighted_normals(sphere), 100.0);
  for (const auto& hit : far) {
    ASSERT_TRUE(hit);
    EXPECT_NEAR(hit->distance, 40.0, 0.5);  // the facets' chords are a little shorter
  }
  // An open sheet has no far side at all.
  const TriangleMesh plane = testing::make_plane(10.0, 8);
  const RayScene open(shared_ray_device(), plane.positions, plane.triangles);
  for (const auto& hit : far_sides(open, plane, testing::area_weighted_normals(plane), 100.0))
    EXPECT_FALSE(hit);
}

TEST(ThinLight, AFaceTurnedTowardsTheRayIsNoFarSide) {
  const TriangleMesh mesh = sheets(10.0, 6, 0.5, false);
  const RayScene scene(shared_ray_device(), mesh.positions, mesh.triangles);
  const std::vector<std::optional<RayHit>> far =
      far_sides(scene, mesh, testing::area_weighted_normals(mesh), 10.0);
  for (std::size_t v = 0; v < top_count(6); ++v) EXPECT_FALSE(far[v]) << v;
}

TEST(ThinLight, KeptAndThroughAreMonotonicAndVanishWhenThick) {
  const ThinLightModel model;
  double kept = thin_kept(0.0, 1.0, model), through = thin_through(0.0, 1.0, model);
  EXPECT_LT(kept, 1.0);
  EXPECT_GT(through, 0.0);
  for (double t = 0.05; t < 20.0; t *= 1.3) {
    const double k = thin_kept(t, 1.0, model), g = thin_through(t, 1.0, model);
    EXPECT_GE(k, kept) << t;
    EXPECT_LE(g, through) << t;
    kept = k;
    through = g;
  }
  EXPECT_NEAR(thin_kept(20.0, 1.0, model), 1.0, 1e-6);
  EXPECT_NEAR(thin_through(20.0, 1.0, model), 0.0, 1e-6);
  // Only t / R matters.
  EXPECT_DOUBLE_EQ(thin_through(0.5, 1.0, model), thin_through(1.0, 2.0, model));
}

TEST(ThinLight, SlabLitFromAboveDimsItsTopAndLightsItsBottom) {
  // blurred 1 on the top sheet, 0 on the bottom one (light from above): the top face loses
  // 1 - kept(t), the bottom one shows through(t); lit alike on both sides, each face gains
  // kept + through - 1, less for a thicker slab.
  const double radius_mm = 0.246, walk = 1.0;
  double previous = 1e9;
  for (const double thickness : {0.1, 0.3, 1.0, 3.0}) {
    const TriangleMesh mesh = sheets(10.0, 8, thickness);
    const RayScene scene(shared_ray_device(), mesh.positions, mesh.triangles);
    const std::vector<Vec3f> normals = testing::area_weighted_normals(mesh);
    std::vector<float> lit(mesh.vertex_count(), 0.0f);
    std::fill(lit.begin(), lit.begin() + static_cast<std::ptrdiff_t>(top_count(8)), 1.0f);
    const std::vector<float> thin = thin_light(scene, mesh, normals, lit, radius_mm);
    const std::size_t centre = testing::nearest_vertex(mesh, {0.0f, 0.0f, 0.0f});
    const std::size_t below =
        testing::nearest_vertex(mesh, {0.0f, 0.0f, static_cast<float>(-thickness)});
    const float top = thin[centre], bottom = thin[below];
    EXPECT_NEAR(top, thin_kept(thickness, walk) - 1.0, 1e-5);
    EXPECT_NEAR(bottom, thin_through(thickness, walk), 1e-5);
    const std::vector<float> both =
        thin_light(scene, mesh, normals, std::vector<float>(mesh.vertex_count(), 1.0f), radius_mm);
    EXPECT_NEAR(both[centre], top + bottom, 1e-5);
    EXPECT_NEAR(both[below], top + bottom, 1e-5);
    EXPECT_LT(both[centre], previous);
    previous = both[centre];
  }
  EXPECT_GT(previous, -1e-3);
}

TEST(ThinLight, ChecksItsInput) {
  const TriangleMesh mesh = sheets(4.0, 2, 0.5);
  const RayScene scene(shared_ray_device(), mesh.positions, mesh.triangles);
  const std::vector<Vec3f> normals = testing::area_weighted_normals(mesh);
  EXPECT_THROW(far_sides(scene, mesh, std::span(normals).first(3), 10.0), Error);
  EXPECT_THROW(thin_light(mesh, std::vector<std::optional<RayHit>>(2), std::vector<float>(2), 0.2),
               Error);
  // No radius, no thin light.
  for (const float value :
       thin_light(scene, mesh, normals, std::vector<float>(mesh.vertex_count(), 1.0f), 0.0))
    EXPECT_EQ(value, 0.0f);
}

}  // namespace
}  // namespace countershade
