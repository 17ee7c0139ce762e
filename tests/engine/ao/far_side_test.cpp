#include "engine/ao/far_side.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <utility>
#include <vector>

#include "engine/base/errors.h"
#include "support/test_meshes.h"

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

/// A ray along the sheets' rim may slip past the far sheet's edge: interior vertices only.
bool interior(const Vec3f& p, double side_mm) {
  return std::max(std::abs(p.x), std::abs(p.y)) < 0.49 * side_mm;
}

TEST(FarSide, OfASlabIsItsThickness) {
  for (const double thickness : {0.05, 0.4, 3.0}) {
    const TriangleMesh mesh = sheets(10.0, 10, thickness);
    const RayScene scene(shared_ray_device(), mesh.positions, mesh.triangles);
    const std::vector<std::optional<RayHit>> far =
        far_sides(scene, mesh, testing::area_weighted_normals(mesh), 10.0);
    const std::vector<float> distance = far_side_distances(far);
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
      if (!interior(mesh.positions[v], 10.0)) continue;
      ASSERT_TRUE(far[v]) << "vertex " << v << ", thickness " << thickness;
      EXPECT_NEAR(distance[v], thickness, 1e-5 + 1e-5 * thickness);
      // The hit is on the other sheet.
      const bool from_top = v < top_count(10);
      EXPECT_EQ(far[v]->triangle >= mesh.triangles.size() / 2, from_top) << v;
    }
  }
}

TEST(FarSide, ReadsAFieldOnTheOtherSide) {
  // 1 on the top sheet, 0 on the bottom one: each sheet reads the other's value.
  const TriangleMesh mesh = sheets(10.0, 8, 0.5);
  const RayScene scene(shared_ray_device(), mesh.positions, mesh.triangles);
  const auto far = far_sides(scene, mesh, testing::area_weighted_normals(mesh), 10.0);
  std::vector<float> lit(mesh.vertex_count(), 0.0f);
  std::fill(lit.begin(), lit.begin() + static_cast<std::ptrdiff_t>(top_count(8)), 1.0f);
  const std::vector<float> read = at_far_sides(mesh, far, lit);
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    if (!interior(mesh.positions[v], 10.0)) continue;
    EXPECT_NEAR(read[v], 1.0f - lit[v], 1e-5f) << v;
  }
  EXPECT_THROW(at_far_sides(mesh, far, std::span(lit).first(3)), Error);
}

TEST(FarSide, ThickOrOpenPartsHaveNoneWithinReach) {
  const TriangleMesh sphere = testing::make_icosphere(20.0, 3);
  const RayScene scene(shared_ray_device(), sphere.positions, sphere.triangles);
  const std::vector<Vec3f> normals = testing::area_weighted_normals(sphere);
  for (const float d : far_side_distances(far_sides(scene, sphere, normals, 8.0)))
    EXPECT_EQ(d, std::numeric_limits<float>::infinity());
  // Reaching across it, the far side is the diameter away.
  for (const auto& hit : far_sides(scene, sphere, normals, 100.0)) {
    ASSERT_TRUE(hit);
    EXPECT_NEAR(hit->distance, 40.0, 0.5);  // the facets' chords are a little shorter
  }
  const TriangleMesh plane = testing::make_plane(10.0, 8);
  const RayScene open(shared_ray_device(), plane.positions, plane.triangles);
  for (const auto& hit : far_sides(open, plane, testing::area_weighted_normals(plane), 100.0))
    EXPECT_FALSE(hit);
}

TEST(FarSide, AFaceTurnedTowardsTheRayIsNone) {
  const TriangleMesh mesh = sheets(10.0, 6, 0.5, false);
  const RayScene scene(shared_ray_device(), mesh.positions, mesh.triangles);
  const auto far = far_sides(scene, mesh, testing::area_weighted_normals(mesh), 10.0);
  for (std::size_t v = 0; v < top_count(6); ++v) EXPECT_FALSE(far[v]) << v;
  const std::vector<Vec3f> normals = testing::area_weighted_normals(mesh);
  EXPECT_THROW(far_sides(scene, mesh, std::span(normals).first(3), 10.0), Error);
}

}  // namespace
}  // namespace countershade
