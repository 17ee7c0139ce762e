#include "engine/shading/counter_shading.h"

#include <algorithm>
#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "engine/base/errors.h"

namespace countershade {
namespace {

constexpr Color3f grey{0.5f, 0.5f, 0.5f};

ShadingOptions percentile(double strength = 1.0) {
  ShadingOptions options;
  options.amplitude = ShadingAmplitude::percentile;
  options.strength = strength;
  return options;
}

TEST(CounterShade, ConstantAoGivesUniformFiftyPercentGrey) {
  const std::vector<float> ao(100, 0.8f);
  const CounterShade cs = counter_shade(ao, ao, percentile());
  EXPECT_EQ(cs.normaliser, 0.0f);
  for (const Color3f& c : cs.colors) EXPECT_EQ(c, grey);
  for (const float d : cs.difference) EXPECT_EQ(d, 0.0f);
  EXPECT_EQ(cs.clipped_fraction, 0.0);
}

TEST(CounterShade, ConstantDifferenceCarriesNoDetail) {
  std::vector<float> ao(50), blurred(50);
  for (std::size_t i = 0; i < ao.size(); ++i)
    ao[i] = 0.5f + 0.25f * (i % 2), blurred[i] = ao[i] - 0.125f;
  const CounterShade cs = counter_shade(ao, blurred, percentile());
  for (const Color3f& c : cs.colors) EXPECT_EQ(c, grey);
}

TEST(CounterShade, PaperMappingCentredOnGrey) {
  // d = (-0.2, -0.1, 0, 0.1, 0.2); the 98th percentile of |d| of five values is the largest.
  const std::vector<float> ao{0.3f, 0.4f, 0.5f, 0.6f, 0.7f}, blurred(5, 0.5f);
  const CounterShade cs = counter_shade(ao, blurred, percentile());
  EXPECT_NEAR(cs.normaliser, 0.2f, 1e-6f);
  const float expected[] = {0.0f, 0.25f, 0.5f, 0.75f, 1.0f};  // 0.5 (1 + d / 0.2)
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_NEAR(cs.difference[i], ao[i] - 0.5f, 1e-7f);
    EXPECT_NEAR(cs.colors[i].r, expected[i], 1e-6f);
    EXPECT_EQ(cs.colors[i].r, cs.colors[i].g);
    EXPECT_EQ(cs.colors[i].g, cs.colors[i].b);
  }
}

TEST(CounterShade, StrengthScalesContrast) {
  std::vector<float> ao(200), blurred(200, 0.5f);
  for (std::size_t i = 0; i < ao.size(); ++i) ao[i] = 0.5f + 0.1f * std::sin(0.37f * i);
  ShadingOptions subtle = percentile(0.25), natural = percentile(0.5);
  const CounterShade a = counter_shade(ao, blurred, subtle);
  const CounterShade b = counter_shade(ao, blurred, natural);
  EXPECT_EQ(a.normaliser, b.normaliser);
  for (std::size_t i = 0; i < ao.size(); ++i)
    EXPECT_NEAR(b.colors[i].r - 0.5f, 2 * (a.colors[i].r - 0.5f), 1e-6f);
  EXPECT_EQ(a.clipped_fraction, 0.0);

  ShadingOptions off = percentile(0);
  for (const Color3f& c : counter_shade(ao, blurred, off).colors) EXPECT_EQ(c, grey);
}

TEST(CounterShade, BaseColourMappingAsDefined) {
  const std::vector<float> ao{0.3f, 0.5f, 0.7f}, blurred(3, 0.5f);
  ShadingOptions options = percentile(1.5);
  options.base_color = {0.2f, 0.4f, 0.8f};
  const CounterShade cs = counter_shade(ao, blurred, options);
  for (std::size_t i = 0; i < 3; ++i) {
    const double dn = cs.difference[i] / cs.normaliser;
    const double f = 1 + 1.5 * dn;
    EXPECT_NEAR(cs.colors[i].r, std::clamp(0.2 * f, 0.0, 1.0), 1e-6);
    EXPECT_NEAR(cs.colors[i].g, std::clamp(0.4 * f, 0.0, 1.0), 1e-6);
    EXPECT_NEAR(cs.colors[i].b, std::clamp(0.8 * f, 0.0, 1.0), 1e-6);
  }
  // dn = -1: 1 + 1.5 * -1 < 0 clamps to black; dn = 1: blue 0.8 * 2.5 clamps to 1.
  EXPECT_EQ(cs.colors[0], (Color3f{0, 0, 0}));
  EXPECT_FLOAT_EQ(cs.colors[2].b, 1.0f);
  EXPECT_NEAR(cs.clipped_fraction, 2.0 / 3.0, 1e-12);
  EXPECT_EQ(cs.clamped_vertices, 2u);
}

TEST(CounterShade, PerVertexBaseColoursReplaceTheBaseColour) {
  const std::vector<float> ao{0.4f, 0.6f}, blurred(2, 0.5f);
  const std::vector<Color3f> scan{{0.8f, 0.2f, 0.1f}, {0.1f, 0.3f, 0.5f}};
  ShadingOptions options = percentile(0.5);
  options.base_colors = scan;
  const CounterShade cs = counter_shade(ao, blurred, options);
  EXPECT_NEAR(cs.colors[0].r, 0.8f * 0.5f, 1e-6f);  // dn = -1: factor 1 - 0.5
  EXPECT_NEAR(cs.colors[0].g, 0.2f * 0.5f, 1e-6f);
  EXPECT_NEAR(cs.colors[1].b, 0.5f * 1.5f, 1e-6f);  // dn = +1: factor 1.5
  EXPECT_NEAR(cs.colors[1].r, 0.1f * 1.5f, 1e-6f);
}

TEST(CounterShade, OneOutlierDoesNotFlattenEverything) {
  std::vector<float> ao(1000), blurred(1000, 0.5f);
  for (std::size_t i = 0; i < ao.size(); ++i) ao[i] = 0.5f + ((i % 2) ? 0.05f : -0.05f);
  ao[7] = 0.5f - 0.5f;  // one deep outlier, ten times the rest
  const CounterShade cs = counter_shade(ao, blurred, percentile());
  EXPECT_NEAR(cs.normaliser, 0.05f, 1e-6f);
  EXPECT_NEAR(cs.colors[1].r, 1.0f, 1e-6f);  // the ordinary detail keeps its full contrast
  EXPECT_EQ(cs.colors[7].r, 0.0f);           // the outlier saturates instead
}

TEST(CounterShade, RejectsMismatchedOrInvalidInput) {
  const std::vector<float> a(3, 0.5f), b(2, 0.5f);
  EXPECT_THROW(counter_shade(a, b, {}), Error);
  ShadingOptions negative;
  negative.strength = -1;
  EXPECT_THROW(counter_shade(a, a, negative), ParamError);
  const std::vector<Color3f> two(2);
  ShadingOptions wrong_count;
  wrong_count.base_colors = two;
  EXPECT_THROW(counter_shade(a, a, wrong_count), Error);
  EXPECT_TRUE(counter_shade({}, {}, {}).colors.empty());
}

ShadingOptions balanced(double strength) {
  ShadingOptions options;
  options.amplitude = ShadingAmplitude::balanced;
  options.strength = strength;
  return options;
}

TEST(CounterShade, BalancedAtStrengthOneMakesThePrintShowTheOpaqueShading) {
  // The print shows albedo x blurred; c (1 + d / B) x B = c x ao when nothing clamps.
  const std::vector<float> ao{0.2f, 0.45f, 0.6f, 0.8f, 0.95f};
  const std::vector<float> blurred{0.3f, 0.5f, 0.55f, 0.7f, 0.9f};
  ShadingOptions options = balanced(1.0);
  options.base_color = {0.5f, 0.4f, 0.3f};
  const CounterShade cs = counter_shade(ao, blurred, options);
  EXPECT_EQ(cs.clamped_vertices, 0u);
  EXPECT_EQ(cs.normaliser, 0.0f);
  for (std::size_t i = 0; i < ao.size(); ++i) {
    EXPECT_NEAR(cs.colors[i].r * blurred[i], 0.5f * ao[i], 1e-6f) << i;
    EXPECT_NEAR(cs.colors[i].g * blurred[i], 0.4f * ao[i], 1e-6f) << i;
    EXPECT_NEAR(cs.colors[i].b * blurred[i], 0.3f * ao[i], 1e-6f) << i;
  }
  // Hand-checked: vertex 0 has d = -0.1, B = 0.3: 0.5 (1 - 1/3) = 1/3.
  EXPECT_NEAR(cs.colors[0].r, 1.0f / 3.0f, 1e-6f);
}

TEST(CounterShade, RestoredOcclusionIsTheShareOfTheDifferenceOnTheBlur) {
  const std::vector<float> ao{0.2f, 0.9f, 0.5f}, blurred{0.4f, 0.6f, 0.5f};
  // Hand-checked: 0.4 + 0.5 x (0.2 - 0.4) = 0.3, 0.6 + 0.5 x 0.3 = 0.75, no difference stays.
  EXPECT_THAT(restored_occlusion(ao, blurred, 0.5),
              testing::Pointwise(testing::FloatNear(1e-6f), std::vector<float>{0.3f, 0.75f, 0.5f}));
  EXPECT_THAT(restored_occlusion(ao, blurred, 1.0), testing::Pointwise(testing::FloatEq(), ao));
  EXPECT_THAT(restored_occlusion(ao, blurred, 0.0),
              testing::Pointwise(testing::FloatEq(), blurred));
  EXPECT_THROW(restored_occlusion(ao, std::vector<float>{0.5f}, 0.5), Error);
  // Given to counter_shade as its ao, balanced at strength 1 the print then shows c x (the
  // restored occlusion): half the crevice's darkening comes back, 0.5 x 0.3 / 0.4 = 0.375.
  const std::vector<float> restored = restored_occlusion(ao, blurred, 0.5);
  EXPECT_NEAR(counter_shade(restored, blurred, balanced(1.0)).colors[0].r, 0.375f, 1e-6f);
}

TEST(CounterShade, BalancedStrengthScalesTheCorrectionLinearly) {
  const std::vector<float> ao{0.4f, 0.6f}, blurred{0.5f, 0.5f};
  const CounterShade half = counter_shade(ao, blurred, balanced(0.5));
  EXPECT_NEAR(half.colors[0].r, 0.5f * (1 - 0.5f * 0.2f), 1e-6f);  // d / B = -0.2
  EXPECT_NEAR(half.colors[1].r, 0.5f * (1 + 0.5f * 0.2f), 1e-6f);
  for (const Color3f& c : counter_shade(ao, blurred, balanced(0.0)).colors) EXPECT_EQ(c, grey);
}

TEST(CounterShade, BalancedClampsToTheUnitRangeAndCountsIt) {
  // ao / blurred = 3 asks for 1.5 x 50 % grey: clamped to white and counted; blurred = 0 (no
  // light reaches the vertex at all) gets the base colour.
  const std::vector<float> ao{0.9f, 0.5f, 0.0f, 0.1f}, blurred{0.3f, 0.5f, 0.0f, 0.4f};
  const CounterShade cs = counter_shade(ao, blurred, balanced(1.0));
  EXPECT_EQ(cs.colors[0], (Color3f{1, 1, 1}));
  EXPECT_EQ(cs.colors[1], grey);
  EXPECT_EQ(cs.colors[2], grey);
  EXPECT_NEAR(cs.colors[3].r, 0.125f, 1e-6f);  // 0.5 x 0.1 / 0.4
  EXPECT_EQ(cs.clamped_vertices, 1u);
  EXPECT_DOUBLE_EQ(cs.clipped_fraction, 0.25);
  // At strength 3 vertex 3 would go below black: 1 + 3 (-0.3 / 0.4) < 0.
  const CounterShade strong = counter_shade(ao, blurred, balanced(3.0));
  EXPECT_EQ(strong.colors[3], (Color3f{0, 0, 0}));
  EXPECT_EQ(strong.clamped_vertices, 2u);
}

ShadingOptions optimised(double strength, double dark_fraction = 0.25) {
  ShadingOptions options;
  options.amplitude = ShadingAmplitude::optimised;
  options.strength = strength;
  options.dark_fraction = dark_fraction;
  return options;
}

TEST(CounterShade, OptimisedIsTheDefault) {
  EXPECT_EQ(ShadingOptions{}.amplitude, ShadingAmplitude::optimised);
}

TEST(CounterShade, OptimisedSolvesThePenalisedFitPerVertex) {
  // blurred = (0.8, 0.8, 0.8, 0.2): mean 0.65, mu = (0.25 x 0.65)^2 = 0.02640625.
  // a = c (b t + mu) / (b^2 + mu) with t = ao at strength 1:
  //   vertex 0, ao 0.9: 0.5 (0.72 + mu) / (0.64 + mu) = 0.5 x 1.120056...
  //   vertex 3 (dark), ao 0.3: 0.5 (0.06 + mu) / (0.04 + mu) = 0.5 x 1.301...
  const std::vector<float> ao{0.9f, 0.8f, 0.7f, 0.3f}, blurred{0.8f, 0.8f, 0.8f, 0.2f};
  const CounterShade cs = counter_shade(ao, blurred, optimised(1.0));
  const double mu = 0.25 * 0.65 * 0.25 * 0.65;
  auto expected = [&](double b, double t) { return 0.5 * (b * t + mu) / (b * b + mu); };
  EXPECT_NEAR(cs.normaliser, 0.25 * 0.65, 1e-6);
  EXPECT_NEAR(cs.colors[0].r, expected(0.8, 0.9), 1e-6);
  EXPECT_EQ(cs.colors[1], grey);  // no difference, no change
  EXPECT_NEAR(cs.colors[2].g, expected(0.8, 0.7), 1e-6);
  EXPECT_NEAR(cs.colors[3].b, expected(0.2, 0.3), 1e-6);
  // The bright vertices get almost the exact ratio c ao / blurred; the dark one much less
  // than its ratio (0.75) -- the ease back towards the base colour.
  EXPECT_NEAR(cs.colors[0].r, 0.5 * 0.9 / 0.8, 0.004);
  EXPECT_LT(cs.colors[3].r, 0.5 + 0.7 * (0.75 - 0.5));
  EXPECT_GT(cs.colors[3].r, 0.5);
}

TEST(CounterShade, OptimisedWithoutPenaltyIsBalanced) {
  const std::vector<float> ao{0.3f, 0.45f, 0.5f, 0.62f}, blurred{0.4f, 0.5f, 0.5f, 0.55f};
  const CounterShade a = counter_shade(ao, blurred, optimised(1.3, 0.0));
  const CounterShade b = counter_shade(ao, blurred, balanced(1.3));
  for (std::size_t i = 0; i < ao.size(); ++i) EXPECT_NEAR(a.colors[i].r, b.colors[i].r, 1e-6);
}

TEST(CounterShade, OptimisedPrintLandsOnTheTargetWhereBright) {
  // The predicted print a x blurred against the target blurred + strength d, for strengths
  // 0.5, 1 and 2: within the penalty's pull (mu / b^2 of the change) of it.
  std::vector<float> ao(300), blurred(300);
  for (std::size_t i = 0; i < ao.size(); ++i) {
    blurred[i] = 0.7f + 0.1f * std::sin(0.1f * i);
    ao[i] = blurred[i] + 0.05f * std::sin(0.77f * i);
  }
  for (const double strength : {0.5, 1.0, 2.0}) {
    const CounterShade cs = counter_shade(ao, blurred, optimised(strength));
    const double mu = cs.normaliser * cs.normaliser;
    for (std::size_t i = 0; i < ao.size(); ++i) {
      const double b = blurred[i], target = b + strength * (ao[i] - b);
      const double print = cs.colors[i].r * b / 0.5;  // relative to the base grey
      EXPECT_NEAR(print, target, std::abs(target - b) * mu / (b * b) + 1e-6) << i;
    }
  }
  EXPECT_EQ(counter_shade(ao, blurred, optimised(1.0)).clamped_vertices, 0u);
}

TEST(CounterShade, OptimisedClampsAndRejectsABadPenalty) {
  const std::vector<float> ao{1.0f, 0.0f}, blurred{0.3f, 0.6f};
  const CounterShade cs = counter_shade(ao, blurred, optimised(4.0));
  EXPECT_EQ(cs.colors[0], (Color3f{1, 1, 1}));
  EXPECT_EQ(cs.colors[1], (Color3f{0, 0, 0}));
  EXPECT_EQ(cs.clamped_vertices, 2u);
  EXPECT_THROW(counter_shade(ao, blurred, optimised(1.0, -0.1)), ParamError);
}

TEST(CounterShade, AmplitudeNamesRoundTrip) {
  for (const auto a :
       {ShadingAmplitude::optimised, ShadingAmplitude::percentile, ShadingAmplitude::balanced})
    EXPECT_EQ(shading_amplitude_from_string(shading_amplitude_name(a)), a);
  EXPECT_THROW(shading_amplitude_from_string("both"), ParamError);
}

}  // namespace
}  // namespace countershade
