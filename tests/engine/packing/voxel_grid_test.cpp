#include "engine/packing/voxel_grid.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "engine/base/errors.h"
#include "engine/geometry/print_size.h"
#include "support/test_meshes.h"

namespace cs = countershade;
using countershade::testing::make_box;
using countershade::testing::make_icosphere;
using countershade::testing::make_plane;

namespace {

cs::TriangleMesh translated(cs::TriangleMesh m, const cs::Vec3f& by) {
  for (cs::Vec3f& p : m.positions) p += by;
  return m;
}

TEST(VoxelizeSolid, AnAlignedCubeFillsExactlyItsVoxels) {
  const cs::VoxelGrid g = cs::voxelize_solid(make_box({0, 0, 0}, {10, 10, 10}), 1.0);
  EXPECT_EQ(g.nx, 10);
  EXPECT_EQ(g.ny, 10);
  EXPECT_EQ(g.nz, 10);
  EXPECT_EQ(g.count(), 1000u);
}

TEST(VoxelizeSolid, AShiftedBoxIsGriddedFromItsOwnCorner) {
  const cs::VoxelGrid g =
      cs::voxelize_solid(make_box({-7, 3, 100}, {-7 + 4.5f, 3 + 2, 100 + 3}), 0.5);
  EXPECT_EQ(g.nx, 9);
  EXPECT_EQ(g.ny, 4);
  EXPECT_EQ(g.nz, 6);
  EXPECT_EQ(g.count(), 9u * 4 * 6);
}

// The surface voxels cover the sphere, so the count lies between the ball's volume and that of
// the ball grown by half a voxel diagonal.
TEST(VoxelizeSolid, ASphereCoversItsVolumeAndLittleMore) {
  const double r = 20, v = 1;
  const cs::VoxelGrid g =
      cs::voxelize_solid(translated(make_icosphere(r, 5), {float(r), float(r), float(r)}), v);
  const double ball = 4.0 / 3 * std::numbers::pi * r * r * r;
  const double grown = 4.0 / 3 * std::numbers::pi * std::pow(r + std::sqrt(3.0) / 2 * v, 3);
  EXPECT_GT(static_cast<double>(g.count()), ball * 0.995);  // the icosphere is a bit inside
  EXPECT_LT(static_cast<double>(g.count()), grown);
}

// A cavity the outside cannot reach (a sphere inside a sphere, inward) is part of the solid: it
// blocks the same space in the build.
TEST(VoxelizeSolid, AnEnclosedCavityCountsAsSolid) {
  cs::TriangleMesh shell = translated(make_icosphere(20, 4), {20, 20, 20});
  const cs::TriangleMesh cavity = translated(make_icosphere(10, 3, true), {20, 20, 20});
  const auto base = static_cast<std::uint32_t>(shell.positions.size());
  shell.positions.insert(shell.positions.end(), cavity.positions.begin(), cavity.positions.end());
  for (cs::Triangle t : cavity.triangles)
    shell.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
  const cs::VoxelGrid solid =
      cs::voxelize_solid(translated(make_icosphere(20, 4), {20, 20, 20}), 1);
  EXPECT_EQ(cs::voxelize_solid(shell, 1).count(), solid.count());
}

// A scan with a hole (a sphere with its bottom cap cut away, a hole 20 mm across, far wider
// than a voxel) still has its inside: the flood fill leaks in, but every inner voxel meets the
// surface along at least five of the six axis directions.
TEST(VoxelizeSolid, AHoleWiderThanAVoxelDoesNotEmptyTheInside) {
  const cs::TriangleMesh closed = translated(make_icosphere(20, 4), {20, 20, 20});
  cs::TriangleMesh open = closed;
  std::erase_if(open.triangles, [&](const cs::Triangle& t) {
    const float z =
        (closed.positions[t[0]].z + closed.positions[t[1]].z + closed.positions[t[2]].z) / 3;
    return z < 20 - 17;
  });
  ASSERT_LT(open.triangles.size(), closed.triangles.size());
  const double full = static_cast<double>(cs::voxelize_solid(closed, 1).count());
  EXPECT_NEAR(static_cast<double>(cs::voxelize_solid(open, 1).count()), full, 0.02 * full);
}

// An open surface (a flat square) has no inside: just the voxels it touches.
TEST(VoxelizeSolid, AnOpenSurfaceIsItsShellOnly) {
  const cs::VoxelGrid g = cs::voxelize_solid(make_plane(10, 8), 1.0);
  EXPECT_EQ(g.nz, 1);
  EXPECT_EQ(g.count(), 100u);
}

TEST(VoxelizeSolid, RefusesABadVoxelAndAnEnormousGrid) {
  const cs::TriangleMesh box = make_box({0, 0, 0}, {10, 10, 10});
  EXPECT_THROW(cs::voxelize_solid(box, 0), cs::ParamError);
  EXPECT_THROW(cs::voxelize_solid(box, -1), cs::ParamError);
  EXPECT_THROW(cs::voxelize_solid(box, std::nan("")), cs::ParamError);
  EXPECT_THROW(cs::voxelize_solid(make_box({0, 0, 0}, {2000, 2000, 2000}), 0.01), cs::ParamError);
}

// One voxel's margin for a gap of 2 voxels: the voxels whose boxes are less than 2 from its
// box, i.e. offsets e with sum max(|e_i| - 1, 0)^2 < 4. Along an axis |e| <= 2 (3 is exactly 2
// away: allowed); every offset with all |e_i| <= 2 has each term at most 1, so a sum of at most
// 3 < 4: the whole 5^3 cube, and nothing beyond it.
TEST(GapMargin, OneVoxelsMarginIsEveryBoxCloserThanTheGap) {
  cs::VoxelGrid one{.nx = 1, .ny = 1, .nz = 1, .voxel_mm = 1, .filled = {1}};
  EXPECT_EQ(cs::gap_margin_extent(2.0), 2);
  const cs::VoxelGrid g = cs::gap_margin(one, 2.0);
  EXPECT_EQ(g.nx, 5);
  EXPECT_EQ(g.nz, 5);
  EXPECT_EQ(g.count(), 125u);
}

// A gap of 1.5 voxels: along an axis |e| - 1 < 1.5, so |e| <= 2 (extent 2); with two offsets
// of 2, 1 + 1 = 2 < 2.25 is inside, with three, 3 > 2.25 is not: the 5^3 cube without its 8
// corners.
TEST(GapMargin, AFractionalGapLeavesOutTheCornersBeyondIt) {
  cs::VoxelGrid one{.nx = 1, .ny = 1, .nz = 1, .voxel_mm = 1, .filled = {1}};
  EXPECT_EQ(cs::gap_margin_extent(1.5), 2);
  const cs::VoxelGrid g = cs::gap_margin(one, 1.5);
  EXPECT_EQ(g.count(), 125u - 8u);
  EXPECT_TRUE(g.at(0, 0, 2));   // two offsets of 2
  EXPECT_FALSE(g.at(0, 0, 0));  // a corner: box distance sqrt 3
}

// A 3 x 2 x 1 box with a gap of 1 voxel: boxes closer than 1 are those that touch it, faces,
// edges and corners: the box grown by one voxel on every side, 5 x 4 x 3 = 60; a gap of 0 is
// the solid itself.
TEST(GapMargin, ABoxsMarginTouchesItOnEverySide) {
  cs::VoxelGrid box{
      .nx = 3, .ny = 2, .nz = 1, .voxel_mm = 1, .filled = std::vector<std::uint8_t>(6, 1)};
  EXPECT_EQ(cs::gap_margin_extent(1.0), 1);
  const cs::VoxelGrid g = cs::gap_margin(box, 1.0);
  EXPECT_EQ(g.count(), 60u);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 3; ++x) EXPECT_TRUE(g.at(x + 1, y + 1, 1));
  EXPECT_EQ(cs::gap_margin_extent(0.0), 0);
  EXPECT_EQ(cs::gap_margin(box, 0.0).count(), 6u);
  EXPECT_THROW(cs::gap_margin(box, -1.0), cs::ParamError);
}

TEST(QuarterTurn, TurnsCounterClockwiseAboutZAndStartsAtTheOrigin) {
  const cs::TriangleMesh box = make_box({0, 0, 0}, {10, 20, 5});
  const cs::TriangleMesh once = cs::quarter_turn(box, 1);
  const cs::BoundingBox b = cs::bounding_box(once.positions);
  EXPECT_NEAR(b.size().x, 20, 1e-5);
  EXPECT_NEAR(b.size().y, 10, 1e-5);
  EXPECT_NEAR(b.min.x, 0, 1e-5);
  // (10, 0, 0) turns to (0, 10, 0), then moves by +20 in x.
  EXPECT_NEAR(once.positions[1].x, 20, 1e-5);
  EXPECT_NEAR(once.positions[1].y, 10, 1e-5);
  const cs::TriangleMesh four = cs::quarter_turn(box, 4);
  for (std::size_t i = 0; i < box.positions.size(); ++i) {
    EXPECT_NEAR(four.positions[i].x, box.positions[i].x, 1e-5);
    EXPECT_NEAR(four.positions[i].y, box.positions[i].y, 1e-5);
  }
  EXPECT_NEAR(cs::quarter_turn(box, -1).positions[1].x, cs::quarter_turn(box, 3).positions[1].x,
              1e-5);
}

// 30 degrees: the 10 x 20 box's footprint becomes 10 cos 30 + 20 sin 30 by 10 sin 30 +
// 20 cos 30; (0, 0) goes to the left of the bed by the 20 mm side's 20 sin 30 = 10 mm.
TEST(TurnAboutZ, AnyWholeAngleAndQuarterTurnsExactly) {
  const cs::TriangleMesh box = make_box({0, 0, 0}, {10, 20, 5});
  const cs::TriangleMesh turned = cs::turn_about_z(box, 30);
  const cs::BoundingBox b = cs::bounding_box(turned.positions);
  const double c = std::sqrt(3.0) / 2;
  EXPECT_NEAR(b.size().x, 10 * c + 10, 1e-5);
  EXPECT_NEAR(b.size().y, 5 + 20 * c, 1e-5);
  EXPECT_NEAR(b.size().z, 5, 1e-6);
  EXPECT_NEAR(b.min.x, 0, 1e-6);
  EXPECT_NEAR(b.min.y, 0, 1e-6);
  EXPECT_NEAR(turned.positions[0].x, 10, 1e-5);  // the corner at the origin
  EXPECT_NEAR(turned.positions[0].y, 0, 1e-5);
  const cs::TriangleMesh quarter = cs::turn_about_z(box, 270);
  EXPECT_EQ(quarter.positions, cs::quarter_turn(box, 3).positions);
}

}  // namespace
