#include "engine/geometry/print_size.h"

#include <cmath>
#include <numbers>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "engine/base/errors.h"
#include "support/geometry_meshes.h"

namespace countershade {
namespace {

using testing::axis_angle;
using testing::make_box;
using testing::rotated;

double determinant(const std::array<std::array<double, 3>, 3>& r) {
  return r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1]) -
         r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0]) +
         r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
}

/// The placed vertices lie in [0, box_mm.max], touching its faces.
void expect_placed_inside(const TriangleMesh& m, const Placement& p, const BuildVolume& v) {
  const double limit[3] = {v.x_mm, v.y_mm, v.z_mm};
  std::vector<Vec3f> placed;
  for (const Vec3f& q : m.positions) placed.push_back(p.apply(q));
  const BoundingBox box = bounding_box(placed);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(box.min[i], 0.0, 1e-3) << "axis " << i;
    EXPECT_NEAR(box.max[i], p.box_mm.max[i], 1e-3) << "axis " << i;
    EXPECT_LE(box.max[i], limit[i]) << "axis " << i;
  }
}

TEST(PrintSize, HeightScalesUniformlyAndPutsTheMinimumCornerAtTheOrigin) {
  const TriangleMesh m = rotated(make_box(1, 2, 4), axis_angle({0, 0, 1}, 0.0));
  SizeRequest request;
  request.height_mm = 10.0;
  const Placement p = place_for_print(m.positions, request);
  EXPECT_DOUBLE_EQ(p.scale, 2.5);
  EXPECT_NEAR(p.box_mm.size().x, 2.5, 1e-9);
  EXPECT_NEAR(p.box_mm.size().y, 5.0, 1e-9);
  EXPECT_NEAR(p.box_mm.size().z, 10.0, 1e-9);
  EXPECT_FALSE(p.shrunk_to_fit);
  expect_placed_inside(m, p, default_profile().volume);
}

TEST(PrintSize, DefaultIsOneHundredMillimetresTallShrunkToFitWhenNeeded) {
  const Placement tall = place_for_print(make_box(1, 1, 2).positions, {});
  EXPECT_NEAR(tall.box_mm.size().z, 100.0, 1e-9);
  EXPECT_FALSE(tall.shrunk_to_fit);

  // Ten times wider than tall: 100 mm in Z would be 1000 mm in X.
  const TriangleMesh wide = make_box(10, 1, 1);
  const Placement shrunk = place_for_print(wide.positions, {});
  EXPECT_TRUE(shrunk.shrunk_to_fit);
  EXPECT_NEAR(shrunk.box_mm.size().x, 203.0, 1e-3);
  expect_placed_inside(wide, shrunk, default_profile().volume);
}

TEST(PrintSize, FitEndsInsideTheVolumeTouchingTheLimitingAxis) {
  const TriangleMesh m = make_box(3, 1, 2, 2);
  SizeRequest request;
  request.fit = true;
  const BuildVolume volume = default_profile().volume;
  const Placement p = place_for_print(m.positions, request, volume);
  EXPECT_LE(p.box_mm.size().x, volume.x_mm);
  EXPECT_LE(p.box_mm.size().y, volume.y_mm);
  EXPECT_LE(p.box_mm.size().z, volume.z_mm);
  EXPECT_NEAR(p.box_mm.size().x, volume.x_mm, 1e-3);  // X limits: 203 / 3 < 204 / 2
  expect_placed_inside(m, p, volume);
}

TEST(PrintSize, TallPartFailsNamingZAndTheExcess) {
  SizeRequest request;
  request.scale = 1.0;
  try {
    place_for_print(make_box(10, 10, 250).positions, request);
    FAIL() << "expected DoesNotFitError";
  } catch (const DoesNotFitError& e) {
    EXPECT_EQ(e.axis(), 'Z');
    EXPECT_NEAR(e.excess_mm(), 46.0, 1e-6);
    EXPECT_THAT(e.what(), ::testing::HasSubstr("Z"));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("46.0 mm too large"));
  }
  request.scale.reset();
  request.height_mm = 204.5;
  EXPECT_THROW(place_for_print(make_box(1, 1, 1).positions, request), DoesNotFitError);
}

TEST(PrintSize, ContradictoryOrInvalidRequestsAreParamErrors) {
  const auto box = make_box(1, 1, 1).positions;
  SizeRequest both;
  both.height_mm = 10;
  both.scale = 2;
  EXPECT_THROW(place_for_print(box, both), ParamError);
  SizeRequest fit_and_height;
  fit_and_height.fit = true;
  fit_and_height.height_mm = 10;
  try {
    place_for_print(box, fit_and_height);
    FAIL() << "expected ParamError";
  } catch (const ParamError& e) {
    EXPECT_EQ(e.key(), "fit");
  }
  SizeRequest negative;
  negative.scale = -1;
  EXPECT_THROW(place_for_print(box, negative), ParamError);
  SizeRequest zero;
  zero.height_mm = 0;
  EXPECT_THROW(place_for_print(box, zero), ParamError);
}

TEST(PrintSize, MinHeightTurnsATallThinBoxFlat) {
  const TriangleMesh m = make_box(10, 20, 100, 3);
  SizeRequest request;
  request.scale = 1.0;
  request.orient = Orientation::min_height;
  const Placement p = place_for_print(m.positions, request);
  EXPECT_NEAR(p.box_mm.size().z, 10.0, 1e-3);
  EXPECT_NEAR(determinant(p.rotation), 1.0, 1e-9);  // turned, never mirrored
  // The long side goes along Y, the printer's longest horizontal axis.
  EXPECT_NEAR(p.box_mm.size().y, 100.0, 1e-3);
  expect_placed_inside(m, p, default_profile().volume);

  SizeRequest keep = request;
  keep.orient = Orientation::keep;
  EXPECT_NEAR(place_for_print(m.positions, keep).box_mm.size().z, 100.0, 1e-9);
}

TEST(PrintSize, YUpStandsTheFilesYAxisUpright) {
  // 10 wide (X), 100 tall along the file's Y, 20 deep (Z): printed 100 mm high.
  const TriangleMesh m = make_box(10, 100, 20, 3);
  SizeRequest request;
  request.scale = 1.0;
  request.orient = Orientation::y_up;
  const Placement p = place_for_print(m.positions, request);
  EXPECT_NEAR(p.box_mm.size().x, 10.0, 1e-9);
  EXPECT_NEAR(p.box_mm.size().y, 20.0, 1e-9);
  EXPECT_NEAR(p.box_mm.size().z, 100.0, 1e-9);
  EXPECT_NEAR(determinant(p.rotation), 1.0, 1e-12);  // turned, never mirrored
  // The file's top (largest Y) is the print's top; its front (largest Z) faces -Y.
  const Vec3f top = p.apply({0, 100, 0}), bottom = p.apply({0, 0, 0});
  EXPECT_GT(top.z, bottom.z + 99);
  EXPECT_LT(p.apply({0, 0, 20}).y, p.apply({0, 0, 0}).y - 19);
  const Vec3f up_normal = p.apply_to_normal({0, 1, 0});
  EXPECT_NEAR(up_normal.z, 1.0f, 1e-6f);
  expect_placed_inside(m, p, default_profile().volume);
  // A height then sizes the file's Y extent.
  SizeRequest sized;
  sized.height_mm = 50;
  sized.orient = Orientation::y_up;
  EXPECT_NEAR(place_for_print(m.positions, sized).box_mm.size().z, 50.0, 1e-9);
}

TEST(PrintSize, MinHeightFindsTheThinDirectionOfATiltedPart) {
  const TriangleMesh m = rotated(make_box(10, 20, 100, 3), axis_angle({0.3, -0.5, 0.8}, 1.1));
  SizeRequest request;
  request.scale = 1.0;
  request.orient = Orientation::min_height;
  const Placement p = place_for_print(m.positions, request);
  EXPECT_NEAR(p.box_mm.size().z, 10.0, 1e-2);
  expect_placed_inside(m, p, default_profile().volume);
}

TEST(PrintSize, MinHeightKeepsAPartThatIsAlreadyFlat) {
  const TriangleMesh m = make_box(50, 60, 5, 2);
  SizeRequest request;
  request.scale = 1.0;
  request.orient = Orientation::min_height;
  const Placement p = place_for_print(m.positions, request);
  EXPECT_EQ(p.rotation, (Placement{}.rotation));
}

TEST(PrintSize, MinHeightTurnsTheFootprintToFit) {
  // 250 mm along X does not fit the 203 mm X axis, but does fit along Y (254 mm).
  const TriangleMesh m = make_box(250, 150, 10);
  SizeRequest request;
  request.scale = 1.0;
  EXPECT_THROW(place_for_print(m.positions, request), DoesNotFitError);
  request.orient = Orientation::min_height;
  const Placement p = place_for_print(m.positions, request);
  EXPECT_NEAR(p.box_mm.size().z, 10.0, 1e-3);
  EXPECT_LE(p.box_mm.size().x, 203.0);
  EXPECT_LE(p.box_mm.size().y, 254.0);
  expect_placed_inside(m, p, default_profile().volume);
}

TEST(PrintSize, NormalsTurnWithThePart) {
  Placement p;
  p.rotation = axis_angle({0, 0, 1}, std::numbers::pi / 2);
  p.scale = 3.0;
  const Vec3f n = p.apply_to_normal({1, 0, 0});
  EXPECT_NEAR(n.x, 0.0f, 1e-6f);
  EXPECT_NEAR(n.y, 1.0f, 1e-6f);
  EXPECT_NEAR(norm(n), 1.0f, 1e-6f);
}

}  // namespace
}  // namespace countershade
