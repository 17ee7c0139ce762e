#include "engine/packing/build_packer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stop_token>

#include "engine/base/errors.h"
#include "engine/geometry/print_size.h"
#include "engine/packing/voxel_grid.h"
#include "support/geometry_meshes.h"
#include "support/test_meshes.h"
#include "support/triangle_distance.h"

namespace cs = countershade;
using countershade::testing::make_box;

namespace {

cs::PackPart box_part(const std::string& name, float x, float y, float z) {
  return {name, make_box({0, 0, 0}, {x, y, z})};
}

std::vector<cs::PackPart> cubes(int count, float side) {
  std::vector<cs::PackPart> parts;
  for (int i = 0; i < count; ++i)
    parts.push_back(box_part("cube" + std::to_string(i), side, side, side));
  return parts;
}

// The placed part's box, from its mesh.
cs::BoundingBox placed_box(const std::vector<cs::PackPart>& parts, const cs::PartPlacement& p) {
  return cs::bounding_box(cs::placed_part(parts[p.part].mesh_mm, p).positions);
}

// Distance between two boxes (0 when they overlap).
double box_distance(const cs::BoundingBox& a, const cs::BoundingBox& b) {
  return cs::testing::box_distance(a.min, a.max, b.min, b.max);
}

// Inside the volume, and the gap from the bed's walls, to `tolerance` mm.
void expect_inside(const cs::BoundingBox& box, const cs::PackOptions& options, double tolerance) {
  const cs::BuildVolume& v = options.printer.volume;
  EXPECT_GE(box.min.x, options.gap_mm - tolerance);
  EXPECT_GE(box.min.y, options.gap_mm - tolerance);
  EXPECT_GE(box.min.z, -tolerance);
  EXPECT_LE(box.max.x, v.x_mm - options.gap_mm + tolerance);
  EXPECT_LE(box.max.y, v.y_mm - options.gap_mm + tolerance);
  EXPECT_LE(box.max.z, v.z_mm + tolerance);
}

// Every part of every build: inside the volume by the gap, at least the gap from every other
// part, and never under a part placed before it (so they come out in reverse order, upwards).
void expect_valid(const std::vector<cs::PackPart>& parts, const cs::PackResult& result,
                  const cs::PackOptions& options) {
  std::vector<int> seen(parts.size(), 0);
  for (const cs::PackedBuild& build : result.builds) {
    double top = 0;
    for (std::size_t i = 0; i < build.placements.size(); ++i) {
      const cs::PartPlacement& p = build.placements[i];
      ++seen[p.part];
      const cs::BoundingBox a = placed_box(parts, p);
      EXPECT_NEAR(a.min.x, p.offset_mm.x, 1e-4);
      expect_inside(a, options, 1e-4);
      top = std::max(top, a.max.z);
      for (std::size_t j = 0; j < i; ++j) {
        const cs::BoundingBox earlier = placed_box(parts, build.placements[j]);
        EXPECT_GE(box_distance(a, earlier), options.gap_mm - 1e-4) << "parts " << j << ", " << i;
        const bool same_columns = a.min.x < earlier.max.x && earlier.min.x < a.max.x &&
                                  a.min.y < earlier.max.y && earlier.min.y < a.max.y;
        if (same_columns) {
          EXPECT_GE(a.min.z, earlier.max.z) << "part under an earlier one";
        }
      }
    }
    EXPECT_NEAR(build.height_mm, top, 1e-4);
  }
  for (std::size_t p = 0; p < parts.size(); ++p) EXPECT_EQ(seen[p], 1) << "part " << p;
}

// The margin for the default 2 mm gap on 1 mm voxels reaches 2 voxels: boxes 2 mm apart are
// the gap apart, wherever the surfaces lie in them.
TEST(PackBuilds, TheMarginReachesTheGapInWholeVoxels) {
  const std::vector<cs::PackPart> parts = cubes(1, 10);
  const cs::PackResult r = cs::pack_builds(parts, {});
  EXPECT_DOUBLE_EQ(r.margin_mm, 2.0);
  EXPECT_DOUBLE_EQ(r.voxel_mm, 1.0);
  ASSERT_EQ(r.builds.size(), 1u);
  EXPECT_DOUBLE_EQ(r.builds[0].parts_volume_mm3, 1000.0);
  cs::PackOptions options;
  options.voxel_mm = 0.8;  // 2.5 voxels: the margin reaches 3, 2.4 mm
  EXPECT_NEAR(cs::pack_builds(parts, options).margin_mm, 2.4, 1e-12);
}

// Twelve 60 mm cubes go side by side (3 x 4 on the 203 x 254 bed: 2 + 60 + 2 + 60 + 2 + 60 =
// 186 mm along X, 2 + 4 x 60 + 3 x 2 = 248 mm along Y, each within 2 mm of the walls), so the
// build is one cube high. A thirteenth finds no room on the bed (6 mm are left along Y): it
// goes onto the cubes, the gap above them, 60 + 2 + 60 = 122 mm. Of the places up there, it
// takes the one closing off the least space under its margin (64 mm square): squarely on the
// corner cube, at (2, 2), the margin's 2 mm strips over the wall's strip and over the gaps
// to the next cubes lie over empty bed on all four sides of the square; moved 2 mm along X and
// Y, to (4, 4), the far strips lie over the next cubes' tops and close nothing off, so it
// closes off half as many columns.
TEST(PackBuilds, PartsGoSideBySideBeforeTheyStack) {
  const cs::PackOptions options;
  std::vector<cs::PackPart> parts = cubes(12, 60);
  cs::PackResult r = cs::pack_builds(parts, options);
  ASSERT_EQ(r.builds.size(), 1u);
  EXPECT_NEAR(r.builds[0].height_mm, 60, 1e-4);
  expect_valid(parts, r, options);

  parts = cubes(13, 60);
  r = cs::pack_builds(parts, options);
  ASSERT_EQ(r.builds.size(), 1u);
  EXPECT_NEAR(r.builds[0].height_mm, 122, 1e-4);
  const cs::PartPlacement& last = r.builds[0].placements.back();
  EXPECT_NEAR(last.offset_mm.z, 62, 1e-4);
  EXPECT_NEAR(last.offset_mm.x, 4, 1e-4);
  EXPECT_NEAR(last.offset_mm.y, 4, 1e-4);
  expect_valid(parts, r, options);
}

// Three 150 mm cubes: one fits the bed, two do not fit side by side (150 + 2 + 150 > 203 and
// > 254) nor on top of each other (150 + 2 + 150 > 204): three builds.
TEST(PackBuilds, PartsThatDoNotFitTogetherMakeMoreBuilds) {
  const std::vector<cs::PackPart> parts = cubes(3, 150);
  const cs::PackResult r = cs::pack_builds(parts, {});
  ASSERT_EQ(r.builds.size(), 3u);
  for (const cs::PackedBuild& b : r.builds) EXPECT_EQ(b.placements.size(), 1u);
  expect_valid(parts, r, {});
}

// A 240 mm bar is longer than the bed's 203 mm X: it fits only turned a quarter, along Y.
TEST(PackBuilds, AQuarterTurnFitsALongBarAlongTheBed) {
  const std::vector<cs::PackPart> parts = {box_part("bar", 240, 20, 20)};
  const cs::PackResult r = cs::pack_builds(parts, {});
  ASSERT_EQ(r.builds.size(), 1u);
  const cs::PartPlacement& p = r.builds[0].placements.at(0);
  EXPECT_TRUE(p.rotation_deg == 90 || p.rotation_deg == 270) << p.rotation_deg;
  EXPECT_NEAR(p.size_mm.x, 20, 1e-4);
  EXPECT_NEAR(p.size_mm.y, 240, 1e-4);
  expect_valid(parts, r, {});

  cs::PackOptions none;
  none.rotation = cs::PackOptions::Rotation::none;
  try {
    (void)cs::pack_builds(parts, none);
    FAIL() << "packed a part that does not fit";
  } catch (const cs::PartDoesNotFitError& e) {
    EXPECT_EQ(e.part(), 0u);
    EXPECT_NE(std::string(e.what()).find("part 1 (bar, 240 x 20 x 20 mm)"), std::string::npos)
        << e.what();
  }
}

// Larger first, lowest build first: a mixed set of boxes, all placed, none too close, none
// under an earlier one; and the same input packs the same way again.
TEST(PackBuilds, MixedBoxesArePlacedOnceApartAndNeverUnderAnEarlierPart) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> side(5, 70);
  std::vector<cs::PackPart> parts;
  for (int i = 0; i < 30; ++i)
    parts.push_back(box_part("box" + std::to_string(i), side(rng), side(rng), side(rng)));
  cs::PackOptions options;
  options.gap_mm = 3;
  const cs::PackResult r = cs::pack_builds(parts, options);
  expect_valid(parts, r, options);
  const cs::PackResult again = cs::pack_builds(parts, options);
  ASSERT_EQ(again.builds.size(), r.builds.size());
  for (std::size_t b = 0; b < r.builds.size(); ++b) {
    ASSERT_EQ(again.builds[b].placements.size(), r.builds[b].placements.size());
    for (std::size_t i = 0; i < r.builds[b].placements.size(); ++i) {
      EXPECT_EQ(again.builds[b].placements[i].part, r.builds[b].placements[i].part);
      EXPECT_EQ(again.builds[b].placements[i].offset_mm.x, r.builds[b].placements[i].offset_mm.x);
    }
  }
}

TEST(PackBuilds, RefusesBadOptionsNamingTheField) {
  const std::vector<cs::PackPart> parts = cubes(1, 10);
  const auto refused_key = [&](const cs::PackOptions& o) {
    try {
      (void)cs::pack_builds(parts, o);
    } catch (const cs::ParamError& e) {
      return e.key();
    }
    return std::string("(accepted)");
  };
  cs::PackOptions o;
  o.gap_mm = 25;
  EXPECT_EQ(refused_key(o), "gap_mm");
  o.gap_mm = -1;
  EXPECT_EQ(refused_key(o), "gap_mm");
  o = {};
  o.voxel_mm = 2;
  EXPECT_EQ(refused_key(o), "voxel_mm");
  o.voxel_mm = 0;
  EXPECT_EQ(refused_key(o), "voxel_mm");
}

TEST(PackBuilds, ReportsProgressAndCanBeCanceled) {
  const std::vector<cs::PackPart> parts = cubes(3, 20);
  std::vector<double> fractions;
  cs::RunControl control;
  control.on_progress = [&](cs::Stage stage, double f) {
    EXPECT_EQ(stage, cs::Stage::packing);
    fractions.push_back(f);
  };
  (void)cs::pack_builds(parts, {}, control);
  ASSERT_FALSE(fractions.empty());
  EXPECT_DOUBLE_EQ(fractions.back(), 1.0);

  std::stop_source stop;
  stop.request_stop();
  cs::RunControl canceled;
  canceled.stop = stop.get_token();
  EXPECT_THROW((void)cs::pack_builds(parts, {}, canceled), cs::Canceled);
}

}  // namespace

TEST(RequireBoxFits, TheBoxWithTheGapToEveryWallMustFitInAnAllowedTurn) {
  cs::PackOptions quarter;  // the Z450's 203 x 254 x 204 mm, gap 2 mm
  cs::PackOptions none;
  none.rotation = cs::PackOptions::Rotation::none;
  // 199 + 2 x 2 = 203: just fits across; 200 does not, but turned it lies along the 254 mm side.
  EXPECT_NO_THROW(cs::require_box_fits(0, "a", {199, 250, 204}, none));
  EXPECT_THROW(cs::require_box_fits(0, "a", {200, 100, 10}, none), cs::PartDoesNotFitError);
  EXPECT_NO_THROW(cs::require_box_fits(0, "a", {200, 100, 10}, quarter));
  // Too wide both ways, or taller than the volume: no turn helps.
  EXPECT_THROW(cs::require_box_fits(0, "a", {200, 200, 10}, quarter), cs::PartDoesNotFitError);
  EXPECT_THROW(cs::require_box_fits(0, "a", {10, 10, 204.5}, quarter), cs::PartDoesNotFitError);
  // Without a gap the 200 mm square fits.
  cs::PackOptions no_gap;
  no_gap.gap_mm = 0;
  EXPECT_NO_THROW(cs::require_box_fits(0, "a", {200, 200, 10}, no_gap));
  try {
    cs::require_box_fits(2, "ball", {300, 300, 300}, quarter);
    ADD_FAILURE() << "no throw";
  } catch (const cs::PartDoesNotFitError& e) {
    EXPECT_EQ(e.part(), 2u);
    EXPECT_NE(std::string(e.what()).find("ball"), std::string::npos);
  }
}

// The exact distance the test below relies on, on hand-checked triangles.
TEST(ExactDistance, TrianglesAtKnownDistances) {
  using cs::testing::triangle_distance;
  using V = cs::Vec3d;
  const cs::testing::TriangleCorners floor{V{0, 0, 0}, V{4, 0, 0}, V{0, 4, 0}};
  // Parallel, 3 above: the face against the face.
  EXPECT_NEAR(triangle_distance(floor, {V{0, 0, 3}, V{1, 0, 3}, V{0, 1, 3}}), 3.0, 1e-12);
  // A vertex 2 beyond the hypotenuse x + y = 4 in the plane: sqrt(2) from (2, 2, 0).
  EXPECT_NEAR(triangle_distance(floor, {V{3, 3, 0}, V{5, 3, 0}, V{3, 5, 0}}), std::sqrt(2.0),
              1e-12);
  // Skew edges: the floor's edge along X (y = 0, z = 0) and an upright edge at x = 2, y = -1,
  // z from -1 to 1: 1 apart at (2, 0, 0) and (2, -1, 0), while every vertex is sqrt(2) or more
  // from the other triangle (only the edge term finds it).
  EXPECT_NEAR(triangle_distance(floor, {V{2, -1, -1}, V{2, -1, 1}, V{2, -3, 0}}), 1.0, 1e-12);
  // Crossing: an upright triangle through the floor's middle, no vertex near it.
  EXPECT_EQ(triangle_distance(floor, {V{1, 1, -1}, V{1, 1, 1}, V{1.5, 1.5, 5}}), 0.0);
  // Meshes: two unit cubes 2.5 apart along X; the search stops at its limit.
  const auto a = make_box({0, 0, 0}, {1, 1, 1});
  const auto b = make_box({3.5, 0, 0}, {4.5, 1, 1});
  EXPECT_NEAR(cs::testing::mesh_distance_up_to(a, b, 10.0), 2.5, 1e-9);
  EXPECT_EQ(cs::testing::mesh_distance_up_to(a, b, 1.0), 1.0);
}

// On the sample scan: copies sized 20 to 50 mm and turned three ways, packed, and checked with
// geometry the packer does not use. Every pair of placed parts is at least the gap apart,
// triangle against triangle (the parts' boxes may overlap: a small part nests by a larger one);
// every vertex is inside the volume by the gap; each placed mesh is its part turned about Z by
// an allowed turn and moved, vertex by vertex (the turn computed here, from the angle the
// placement names). Returns how many parts took a turn that is not a quarter turn.
int expect_scans_apart(const cs::TriangleMesh& scan, int part_count,
                       const cs::PackOptions& options) {
  constexpr cs::Orientation kTurns[] = {cs::Orientation::y_up, cs::Orientation::keep,
                                        cs::Orientation::min_height};
  std::vector<cs::PackPart> parts;
  for (int i = 0; i < part_count; ++i) {
    cs::SizeRequest request;
    request.height_mm = 20.0 + 30.0 * i / (part_count - 1);
    request.orient = kTurns[i % 3];
    const cs::Placement placement = cs::place_for_print(scan.positions, request);
    cs::PackPart part{"bunny" + std::to_string(i), scan};
    for (auto& p : part.mesh_mm.positions) p = placement.apply(p);
    parts.push_back(std::move(part));
  }
  const cs::PackResult result = cs::pack_builds(parts, options);
  EXPECT_EQ(result.builds.size(), 1u);
  if (result.builds.empty()) return 0;
  const auto& placements = result.builds[0].placements;
  EXPECT_EQ(placements.size(), parts.size());

  const std::vector<int> allowed = cs::allowed_turns_deg(options);
  std::vector<cs::TriangleMesh> placed;
  int nested_boxes = 0, slanted = 0;
  for (const auto& p : placements) {
    EXPECT_NE(std::find(allowed.begin(), allowed.end(), p.rotation_deg), allowed.end())
        << p.rotation_deg << " degrees is not an allowed turn";
    slanted += p.rotation_deg % 90 != 0;
    placed.push_back(cs::placed_part(parts[p.part].mesh_mm, p));
    // Vertex by vertex: each vertex's offset from vertex 0 is the part's own, turned about Z by
    // the placement's angle (heights unchanged), and the box starts at the offset.
    const cs::TriangleMesh& original = parts[p.part].mesh_mm;
    const cs::TriangleMesh& moved = placed.back();
    EXPECT_EQ(moved.positions.size(), original.positions.size());
    const double angle = p.rotation_deg * std::numbers::pi / 180;
    const double c = std::cos(angle), s = std::sin(angle);
    for (std::size_t v = 1; v < original.positions.size(); v += 997) {
      const cs::Vec3d d = cs::Vec3d(original.positions[v]) - cs::Vec3d(original.positions[0]);
      const cs::Vec3d expected{c * d.x - s * d.y, s * d.x + c * d.y, d.z};
      const cs::Vec3d got = cs::Vec3d(moved.positions[v]) - cs::Vec3d(moved.positions[0]);
      EXPECT_LT(norm(got - expected), 1e-3) << "vertex " << v << " at " << p.rotation_deg;
    }
    const cs::BoundingBox box = cs::bounding_box(moved.positions);
    EXPECT_LT(norm(box.min - p.offset_mm), 1e-3);
    expect_inside(box, options, 1e-3);
  }
  double closest = INFINITY;
  for (std::size_t i = 0; i < placed.size(); ++i) {
    const cs::BoundingBox bi = cs::bounding_box(placed[i].positions);
    for (std::size_t j = 0; j < i; ++j) {
      const cs::BoundingBox bj = cs::bounding_box(placed[j].positions);
      const bool boxes_overlap = bi.min.x < bj.max.x && bj.min.x < bi.max.x &&
                                 bi.min.y < bj.max.y && bj.min.y < bi.max.y &&
                                 bi.min.z < bj.max.z && bj.min.z < bi.max.z;
      nested_boxes += boxes_overlap;
      const double d = cs::testing::mesh_distance_up_to(placed[i], placed[j], 10.0);
      closest = std::min(closest, d);
      EXPECT_GE(d, options.gap_mm - 1e-3)
          << parts[placements[i].part].name << " and " << parts[placements[j].part].name;
    }
  }
  // The check must have had something to judge: parts near each other, within two voxels of
  // the gap somewhere (the margin keeps voxel boxes the gap apart, and a surface lies anywhere
  // in its boundary voxels, so the closest surfaces are the gap plus up to two voxels apart).
  EXPECT_LT(closest, options.gap_mm + 2 * options.voxel_mm) << "closest pair " << closest << " mm";
  testing::Test::RecordProperty("closest_mm", std::to_string(closest));
  testing::Test::RecordProperty("overlapping_boxes", std::to_string(nested_boxes));
  return slanted;
}

TEST(PackBuilds, RealScansEndUpAtLeastTheGapApartTriangleAgainstTriangle) {
  const auto scan = cs::testing::load_bunny();
  if (!scan) GTEST_SKIP() << "../shared/meshes/stanford-bunny.obj is absent";
  cs::PackOptions options;                   // 2 mm gap, quarter turns, 1 mm voxels
  options.printer.volume = {120, 120, 204};  // a small bed, so that parts crowd each other
  EXPECT_EQ(expect_scans_apart(*scan, 8, options), 0);
}

// Free turns (every 15 degrees): the same exact checks hold for slanted parts, whose voxels
// are those of the slanted mesh; the search uses some slanted turns, and only multiples of 15.
// With a 30-degree step, only multiples of 30.
TEST(PackBuilds, FreeTurnsKeepTheGapTriangleAgainstTriangleAndOnlyTheAllowedAngles) {
  const auto scan = cs::testing::load_bunny();
  if (!scan) GTEST_SKIP() << "../shared/meshes/stanford-bunny.obj is absent";
  cs::PackOptions options;
  options.printer.volume = {120, 120, 204};
  options.rotation = cs::PackOptions::Rotation::free;
  EXPECT_GT(expect_scans_apart(*scan, 8, options), 0);
  options.free_step_deg = 30;
  EXPECT_GT(expect_scans_apart(*scan, 5, options), 0);
}

// A 280 mm bar fits the 203 x 254 bed neither straight nor turned a quarter, but at 60 degrees
// (footprint 280 cos 60 + 8 sin 60 = 146.9 by 280 sin 60 + 8 cos 60 = 246.5 mm, the gap to the
// walls included 250.5 < 254), and at no other multiple of 15 (45: 203.6 + 4 > 203; 75: 272.5).
TEST(PackBuilds, AFreeTurnFitsABarAlongTheBedsDiagonal) {
  const std::vector<cs::PackPart> parts = {box_part("bar", 280, 8, 8)};
  cs::PackOptions options;
  EXPECT_THROW((void)cs::pack_builds(parts, options), cs::PartDoesNotFitError);
  options.rotation = cs::PackOptions::Rotation::free;
  const cs::PackResult r = cs::pack_builds(parts, options);
  ASSERT_EQ(r.builds.size(), 1u);
  const cs::PartPlacement& p = r.builds[0].placements.at(0);
  EXPECT_EQ(p.rotation_deg % 60, 0);
  EXPECT_NE(p.rotation_deg % 180, 0);
  EXPECT_NEAR(p.size_mm.x, 280 * 0.5 + 8 * std::sqrt(3.0) / 2, 1e-3);
  EXPECT_NEAR(p.size_mm.y, 280 * std::sqrt(3.0) / 2 + 8 * 0.5, 1e-3);
  expect_valid(parts, r, options);
}

TEST(PackBuilds, TheAllowedTurns) {
  cs::PackOptions options;
  EXPECT_EQ(cs::allowed_turns_deg(options), (std::vector<int>{0, 90, 180, 270}));
  options.rotation = cs::PackOptions::Rotation::none;
  EXPECT_EQ(cs::allowed_turns_deg(options), (std::vector<int>{0}));
  options.rotation = cs::PackOptions::Rotation::free;
  const std::vector<int> free = cs::allowed_turns_deg(options);
  ASSERT_EQ(free.size(), 24u);
  for (std::size_t k = 0; k < free.size(); ++k) EXPECT_EQ(free[k], 15 * static_cast<int>(k));
  options.free_step_deg = 45;
  EXPECT_EQ(cs::allowed_turns_deg(options), (std::vector<int>{0, 45, 90, 135, 180, 225, 270, 315}));
  for (const int bad : {0, 7, 60, 90, -15}) {
    options.free_step_deg = bad;
    try {
      (void)cs::pack_builds(cubes(1, 10), options);
      ADD_FAILURE() << "step " << bad << " accepted";
    } catch (const cs::ParamError& e) {
      EXPECT_EQ(e.key(), "rotate_step_deg") << bad;
    }
  }
  EXPECT_EQ(cs::rotation_from_name("free"), cs::PackOptions::Rotation::free);
  EXPECT_EQ(cs::rotation_name(cs::PackOptions::Rotation::quarter), "quarter");
  EXPECT_FALSE(cs::rotation_from_name("any").has_value());
}
