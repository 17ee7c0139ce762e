#include "engine/geometry/print_estimate.h"

#include <gtest/gtest.h>

#include "engine/base/errors.h"
#include "support/geometry_meshes.h"
#include "support/test_meshes.h"

namespace countershade {
namespace {

TEST(PrintEstimate, TenMillimetresAtTheThickLayerIs99LayersAndAboutHalfAnHour) {
  const PrintEstimate e = estimate_print(10.0, 0.102);
  EXPECT_EQ(e.layers, 99);
  EXPECT_NEAR(e.minutes_nominal, 30.0, 0.5);  // the paper: "about 30 minutes"
  EXPECT_NEAR(e.minutes_fastest, 99 / 4.0, 1e-9);
  EXPECT_NEAR(e.minutes_slowest, 99 / 2.0, 1e-9);
  EXPECT_DOUBLE_EQ(e.drying_minutes, 90.0);
  EXPECT_DOUBLE_EQ(e.height_mm, 10.0);
  EXPECT_DOUBLE_EQ(e.layer_mm, 0.102);
}

TEST(PrintEstimate, ExactMultiplesAreNotRoundedUp) {
  EXPECT_EQ(estimate_print(10.2, 0.102).layers, 100);
  EXPECT_EQ(estimate_print(8.9, 0.089).layers, 100);
  EXPECT_EQ(estimate_print(8.9001, 0.089).layers, 101);
  EXPECT_EQ(estimate_print(0.0, 0.089).layers, 0);
}

TEST(PrintEstimate, ThinnerLayersTakeLonger) {
  EXPECT_GT(estimate_print(50, 0.089).minutes_nominal, estimate_print(50, 0.102).minutes_nominal);
}

TEST(PrintEstimate, UnknownLayerOrBadHeightIsAParamError) {
  try {
    estimate_print(10.0, 0.1);
    FAIL() << "expected ParamError";
  } catch (const ParamError& e) {
    EXPECT_EQ(e.key(), "layer_mm");
  }
  EXPECT_THROW(estimate_print(-1.0, 0.102), ParamError);
}

TEST(PartMeasures, ClosedBoxVolumeAndArea) {
  const PartMeasures m = measure_part(testing::make_box(10, 20, 30, 3));
  EXPECT_NEAR(m.volume_cm3, 6.0, 1e-6);
  EXPECT_NEAR(m.area_mm2, 2 * (200 + 300 + 600), 1e-3);
  EXPECT_TRUE(m.closed);
}

TEST(PartMeasures, SphereVolumeAndAreaApproachTheFormulas) {
  const double r = 10.0;
  const PartMeasures m = measure_part(testing::make_icosphere(r, 5));
  EXPECT_NEAR(m.volume_cm3, 4.0 / 3.0 * 3.14159265358979 * r * r * r / 1000.0, 0.005 * 4.19);
  EXPECT_NEAR(m.area_mm2, 4 * 3.14159265358979 * r * r, 0.005 * 1257);
  EXPECT_TRUE(m.closed);
}

TEST(PartMeasures, OpenPlaneIsNotClosed) {
  const PartMeasures m = measure_part(testing::make_plane(10.0, 5));
  EXPECT_FALSE(m.closed);
  EXPECT_NEAR(m.area_mm2, 100.0, 1e-3);
}

}  // namespace
}  // namespace countershade
