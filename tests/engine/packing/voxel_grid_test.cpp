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

// A single voxel grown by 2: the integer points within distance 2 of the centre,
// 1 + 6 + 12 + 8 + 6 = 33 (squared norms 0 to 4), in a 5^3 grid with the voxel at its middle.
TEST(GrownBy, OneVoxelGrowsIntoTheBallOfItsRadius) {
  cs::VoxelGrid one{.nx = 1, .ny = 1, .nz = 1, .voxel_mm = 1, .filled = {1}};
  const cs::VoxelGrid g = cs::grown_by(one, 2);
  EXPECT_EQ(g.nx, 5);
  EXPECT_EQ(g.nz, 5);
  EXPECT_EQ(g.count(), 33u);
  EXPECT_TRUE(g.at(2, 2, 2));
  EXPECT_TRUE(g.at(0, 2, 2));
  EXPECT_FALSE(g.at(0, 0, 2));  // squared distance 8
  EXPECT_TRUE(g.at(1, 1, 1));   // squared distance 3
}

// A 3 x 2 x 1 box grown by 1: the digital ball of radius 1 is the voxel and its six face
// neighbours, so the box gains one layer on each face and nothing at edges or corners (squared
// distance 2 or more): 6 + 2 * (2*1) + 2 * (3*1) + 2 * (3*2) = 28.
TEST(GrownBy, ABoxKeepsItsVoxelsAndGainsExactlyTheBallAroundIt) {
  cs::VoxelGrid box{
      .nx = 3, .ny = 2, .nz = 1, .voxel_mm = 1, .filled = std::vector<std::uint8_t>(6, 1)};
  const cs::VoxelGrid g = cs::grown_by(box, 1);
  EXPECT_EQ(g.count(), 28u);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 3; ++x) EXPECT_TRUE(g.at(x + 1, y + 1, 1));
  EXPECT_EQ(cs::grown_by(box, 0).count(), 6u);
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

}  // namespace
