// The plate's features have the widths and depths its table states, measured on the mesh; the
// printable mesh is closed and fits the Z450.
#include "engine/calibration/calibration_plate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <utility>

#include "engine/base/errors.h"
#include "engine/geometry/print_estimate.h"

namespace countershade {
namespace {

/// The row of the grid nearest y.
std::size_t row_near(const PlateTop& top, double y) {
  std::size_t best = 0;
  for (std::size_t r = 0; r < top.ys.size(); ++r)
    if (std::abs(top.ys[r] - y) < std::abs(top.ys[best] - y)) best = r;
  return best;
}

TEST(CalibrationPlate, TableStatesSixGroovesAndSixBumpsAFifthOfTheirWidthDeep) {
  const CalibrationPlate plate = calibration_plate();
  ASSERT_EQ(plate.features.size(), 12u);
  const double widths[] = {0.5, 0.8, 1.2, 2.0, 3.0, 5.0};
  for (std::size_t i = 0; i < 12; ++i) {
    const PlateFeature& f = plate.features[i];
    EXPECT_EQ(f.kind, i < 6 ? PlateFeature::Kind::bump : PlateFeature::Kind::groove);
    EXPECT_DOUBLE_EQ(f.width_mm, widths[i % 6]);
    EXPECT_DOUBLE_EQ(f.depth_mm, 0.2 * widths[i % 6]);
  }
}

class PlateSizes : public ::testing::TestWithParam<double> {};

TEST_P(PlateSizes, FeaturesOnTheMeshHaveTheStatedWidthAndDepth) {
  const CalibrationPlate plate = calibration_plate({.width_mm = GetParam()});
  const PlateTop top = plate_top(plate);
  for (const PlateFeature& f : plate.features) {
    const std::size_t r = row_near(top, (f.y0_mm + f.y1_mm) / 2);
    // The relief's extent: the last flat vertex on each side of the feature, and its extreme.
    double left = -1e9, right = 1e9, extreme = 0;
    for (std::size_t c = 0; c < top.xs.size(); ++c) {
      const double x = top.xs[c], z = top.mesh.positions[top.index(c, r)].z;
      if (std::abs(x - f.centre_x_mm) > f.cell_half_mm) continue;
      if (std::abs(z) < 1e-9) {
        if (x < f.centre_x_mm) left = std::max(left, x);
        if (x > f.centre_x_mm) right = std::min(right, x);
      } else if (std::abs(z) > std::abs(extreme)) {
        extreme = z;
      }
    }
    EXPECT_NEAR(right - left, f.width_mm, 1e-4) << f.centre_x_mm;
    EXPECT_NEAR(std::abs(extreme), f.depth_mm, 1e-5) << f.centre_x_mm;
    EXPECT_EQ(extreme < 0, f.kind == PlateFeature::Kind::groove) << f.centre_x_mm;
    // Flat beside it: the cell's border is outside every other feature.
    EXPECT_EQ(plate_height_mm(plate, f.centre_x_mm + f.cell_half_mm, top.ys[r]), 0.0);
  }
}

TEST_P(PlateSizes, MeshIsClosedOrientedAndFitsTheZ450) {
  const CalibrationPlate plate = calibration_plate({.width_mm = GetParam()});
  const PlateMesh printable = plate_mesh(plate);
  const TriangleMesh& mesh = printable.mesh;
  ASSERT_EQ(printable.colors.size(), mesh.vertex_count());
  // Each directed edge once, and its reverse once: closed and consistently oriented.
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> edges;
  for (const Triangle& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) ++edges[{t[k], t[(k + 1) % 3]}];
  for (const auto& [edge, count] : edges) {
    ASSERT_EQ(count, 1);
    ASSERT_EQ(edges.count({edge.second, edge.first}), 1u);
  }
  Vec3f lo = mesh.positions[0], hi = mesh.positions[0];
  for (const Vec3f& p : mesh.positions) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], p[a]);
      hi[a] = std::max(hi[a], p[a]);
    }
  }
  EXPECT_NEAR(hi.x - lo.x, plate.width_mm, 1e-4);
  EXPECT_NEAR(hi.y - lo.y, plate.depth_mm, 1e-4);
  const BuildVolume& z450 = default_profile().volume;
  EXPECT_LE(hi.x - lo.x, z450.x_mm);
  EXPECT_LE(hi.y - lo.y, z450.y_mm);
  EXPECT_LE(hi.z - lo.z, z450.z_mm);
}

INSTANTIATE_TEST_SUITE_P(Widths, PlateSizes, ::testing::Values(50.0, 70.0, 200.0));

TEST(CalibrationPlate, ColoursAreTheWedgeFiducialsAndBase) {
  const CalibrationPlate plate = calibration_plate();
  ASSERT_EQ(plate.wedge.size(), 8u);
  for (std::size_t i = 0; i < plate.wedge.size(); ++i) {
    const PlateRect& a = plate.wedge[i].area;
    EXPECT_FLOAT_EQ(plate_albedo(plate, a.centre_x(), a.centre_y()), plate.wedge[i].albedo);
    if (i > 0) {
      EXPECT_GT(plate.wedge[i].albedo, plate.wedge[i - 1].albedo);
    }
  }
  for (const PlateRect& r : plate.fiducials)
    EXPECT_EQ(plate_albedo(plate, r.centre_x(), r.centre_y()), plate.fiducial_albedo);
  EXPECT_EQ(plate_albedo(plate, 35, 31.5), plate.base_albedo);
}

TEST(CalibrationPlate, RefusesAWidthOutsideTheTray) {
  EXPECT_THROW(calibration_plate({.width_mm = 30}), ParamError);
  EXPECT_THROW(calibration_plate({.width_mm = 250}), ParamError);
}

}  // namespace
}  // namespace countershade
