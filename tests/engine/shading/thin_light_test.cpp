#include "engine/shading/thin_light.h"

#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "engine/base/errors.h"

namespace countershade {
namespace {

constexpr float kNone = std::numeric_limits<float>::infinity();
constexpr double kRadiusMm = 0.246;  // a walk radius R of 1 mm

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
  // Only t / R matters, and the reach is max_thickness walk radii.
  EXPECT_DOUBLE_EQ(thin_through(0.5, 1.0, model), thin_through(1.0, 2.0, model));
  EXPECT_NEAR(thin_reach_mm(kRadiusMm, model), 8.0, 1e-12);
}

TEST(ThinLight, SlabLitFromAboveDimsItsTopAndLightsItsBottom) {
  // A slab's top face lit (blurred 1) and its bottom not (0): the top loses 1 - kept(t), the
  // bottom shows through(t). Lit alike on both sides, each face gains kept + through - 1,
  // less for a thicker slab, and nothing once it is thick.
  double previous = 1e9;
  for (const float t : {0.1f, 0.3f, 1.0f, 3.0f, 30.0f}) {
    const std::vector<float> thickness{t, t};
    const std::vector<float> from_above = thin_light(thickness, std::vector<float>{1.0f, 0.0f},
                                                     std::vector<float>{0.0f, 1.0f}, kRadiusMm);
    EXPECT_NEAR(from_above[0], thin_kept(t, 1.0) - 1.0, 1e-6);
    EXPECT_NEAR(from_above[1], thin_through(t, 1.0), 1e-6);
    const std::vector<float> both = thin_light(thickness, std::vector<float>{1.0f, 1.0f},
                                               std::vector<float>{1.0f, 1.0f}, kRadiusMm);
    EXPECT_NEAR(both[0], from_above[0] + from_above[1], 1e-6);
    EXPECT_LT(both[0], previous);
    previous = both[0];
  }
  EXPECT_NEAR(previous, 0.0, 1e-6);
}

TEST(ThinLight, NoFarSideOrNoRadiusGivesNone) {
  const std::vector<float> ones(3, 1.0f);
  for (const float v : thin_light(std::vector<float>(3, kNone), ones, ones, kRadiusMm))
    EXPECT_EQ(v, 0.0f);
  for (const float v : thin_light(std::vector<float>(3, 0.2f), ones, ones, 0.0)) EXPECT_EQ(v, 0.0f);
  EXPECT_THROW(thin_light(std::vector<float>(2, 0.2f), ones, ones, kRadiusMm), Error);
}

}  // namespace
}  // namespace countershade
