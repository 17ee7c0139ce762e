// Counter-shading a texture: the factor per vertex is counter_shade's own (every amplitude),
// strength 0 leaves every texel as it was, a uniform factor scales every covered texel by it
// (in linear light), factors are interpolated with barycentrics, uncovered texels keep their
// colour, and the padding ring takes its neighbours' factor.
#include "engine/shading/texture_shading.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "engine/shading/texture_sampling.h"
#include "support/textured_fixtures.h"

namespace countershade {
namespace {

/// One quad covering the whole UV square (two triangles), vertex gains given, one image.
TexturedMesh quad(Image image, ColorEncoding encoding) {
  TexturedMesh m;
  m.mesh.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  m.mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
  m.corner_uv = {{TexCoord{0, 0}, {1, 0}, {1, 1}}, {TexCoord{0, 0}, {1, 1}, {0, 1}}};
  m.face_material = {0, 0};
  m.materials = {{"m", {1, 1, 1}, 0}};
  m.images = {{"t.png", std::move(image), encoding}};
  return m;
}

TEST(ShadingGain, IsCounterShadesFactorInEveryAmplitude) {
  const std::vector<float> ao = {1.0f, 0.8f, 0.5f, 0.9f, 0.7f};
  const std::vector<float> blurred = {0.9f, 0.85f, 0.6f, 0.8f, 0.75f};
  for (auto amplitude :
       {ShadingAmplitude::optimised, ShadingAmplitude::balanced, ShadingAmplitude::percentile}) {
    ShadingOptions options;
    options.amplitude = amplitude;
    options.base_color = {0.25f, 0.25f, 0.25f};  // small enough that nothing clamps
    const CounterShade reference = counter_shade(ao, blurred, options);
    const std::vector<float> gain = shading_gain(ao, blurred, options);
    ASSERT_EQ(gain.size(), ao.size());
    for (std::size_t i = 0; i < ao.size(); ++i)
      EXPECT_NEAR(gain[i] * 0.25f, reference.colors[i].r, 1e-6f)
          << shading_amplitude_name(amplitude) << " vertex " << i;
  }
}

TEST(ShadingGain, StrengthZeroIsExactlyOne) {
  ShadingOptions options;
  options.strength = 0;
  for (float g : shading_gain(std::vector<float>{1.0f, 0.3f, 0.6f},
                              std::vector<float>{0.5f, 0.4f, 0.9f}, options))
    EXPECT_EQ(g, 1.0f);
}

TEST(TextureShading, GainOneLeavesEveryTexelAsItWas) {
  const TexturedMesh m =
      quad(testing::checkerboard(32, 4, {200, 40, 40}, {3, 250, 128}), ColorEncoding::srgb);
  const TextureShading shaded = shade_textures(m, std::vector<float>(4, 1.0f));
  ASSERT_EQ(shaded.images.size(), 1u);
  EXPECT_TRUE(shaded.images[0] == m.images[0].pixels);
  EXPECT_EQ(shaded.texels_shaded, 32u * 32u);
  EXPECT_EQ(shaded.texels_clamped, 0u);
}

TEST(TextureShading, AUniformGainScalesLinearTexels) {
  const TexturedMesh m = quad(Image(16, 16, Rgb8{200, 100, 50}), ColorEncoding::linear);
  const TextureShading shaded = shade_textures(m, std::vector<float>(4, 0.5f));
  for (const Rgb8& t : shaded.images[0].pixels()) EXPECT_EQ(t, (Rgb8{100, 50, 25}));
}

TEST(TextureShading, AnSrgbTexelIsScaledInLinearLight) {
  const TexturedMesh m = quad(Image(8, 8, Rgb8{188, 188, 188}), ColorEncoding::srgb);
  const TextureShading shaded = shade_textures(m, std::vector<float>(4, 0.5f));
  // sRGB 188 is linear 0.5029; half of it is 0.2515, sRGB 137.
  EXPECT_EQ(shaded.images[0].at(3, 3), (Rgb8{137, 137, 137}));
}

TEST(TextureShading, GainsAreInterpolatedWithBarycentrics) {
  // Gain 1 at u = 0 and 0 at u = 1: a texel centre at u = (x + 0.5) / 16 gets 1 - u.
  const TexturedMesh m = quad(Image(16, 16, Rgb8{255, 255, 255}), ColorEncoding::linear);
  const TextureShading shaded = shade_textures(m, std::vector<float>{1.0f, 0.0f, 0.0f, 1.0f});
  for (int x = 0; x < 16; ++x) {
    const double u = (x + 0.5) / 16;
    EXPECT_NEAR(shaded.images[0].at(x, 7).r, 255.0 * (1 - u), 0.51) << "x " << x;
  }
}

TEST(TextureShading, UncoveredTexelsKeepTheirColourBeyondThePadding) {
  // One triangle over the lower-left half of the UV square (below the diagonal u = v).
  TexturedMesh m = quad(Image(16, 16, Rgb8{255, 255, 255}), ColorEncoding::linear);
  m.mesh.triangles.pop_back();
  m.corner_uv.pop_back();
  m.face_material.pop_back();
  const TextureShading shaded = shade_textures(m, std::vector<float>(4, 0.5f));
  // Texel (x, y) has its centre at u = (x + 1/2) / 16, v = 1 - (y + 1/2) / 16: it is under
  // the triangle (v <= u) when x + y >= 15.
  const Image& image = shaded.images[0];
  EXPECT_EQ(image.at(15, 15), (Rgb8{128, 128, 128}));
  EXPECT_EQ(image.at(8, 7), (Rgb8{128, 128, 128}));  // on the diagonal edge
  EXPECT_EQ(image.at(8, 6), (Rgb8{128, 128, 128}));  // first padding ring
  EXPECT_EQ(image.at(7, 6), (Rgb8{128, 128, 128}));  // second ring
  EXPECT_EQ(image.at(6, 6), (Rgb8{255, 255, 255}));  // beyond the padding
  EXPECT_EQ(image.at(0, 0), (Rgb8{255, 255, 255}));
}

TEST(TextureSampling, EightBitSrgbRoundTripsExactly) {
  for (int b = 0; b < 256; ++b) {
    const auto byte = static_cast<std::uint8_t>(b);
    EXPECT_EQ(encode_channel(decode_channel(byte, ColorEncoding::srgb), ColorEncoding::srgb), byte);
    EXPECT_EQ(encode_channel(decode_channel(byte, ColorEncoding::linear), ColorEncoding::linear),
              byte);
  }
}

TEST(TextureSampling, SrgbEncodingIsTheNearestCodeOfTheStandardsFormula) {
  // IEC 61966-2-1's curve, rounded to the nearest 8-bit code: the reference the encoder's
  // table must reproduce for every value, here a million evenly spaced ones and each code's
  // boundary's neighbours, and out of range.
  auto reference = [](float linear) {
    const double c = std::clamp(static_cast<double>(linear), 0.0, 1.0);
    const double e = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
    return static_cast<std::uint8_t>(std::lround(e * 255.0));
  };
  std::size_t mismatches = 0;
  for (int i = 0; i <= 1'000'000; ++i) {
    const float v = static_cast<float>(i) / 1e6f;
    mismatches += encode_channel(v, ColorEncoding::srgb) != reference(v);
  }
  for (int k = 0; k < 255; ++k) {
    // The linear value where the code steps from k to k + 1, and the floats around it.
    const double e = (k + 0.5) / 255.0;
    const auto step =
        static_cast<float>(e <= 0.04045 ? e / 12.92 : std::pow((e + 0.055) / 1.055, 2.4));
    float v = step;
    for (int n = 0; n < 4; ++n) v = std::nextafter(v, 0.0f);
    for (int n = 0; n < 8; ++n, v = std::nextafter(v, 1.0f))
      mismatches += encode_channel(v, ColorEncoding::srgb) != reference(v);
  }
  EXPECT_EQ(mismatches, 0u);
  EXPECT_EQ(encode_channel(-0.5f, ColorEncoding::srgb), 0);
  EXPECT_EQ(encode_channel(7.0f, ColorEncoding::srgb), 255);
}

TEST(TextureSampling, VertexColoursOfAFlatTextureAreItsLinearColour) {
  const TexturedMesh m = quad(Image(8, 8, Rgb8{188, 255, 0}), ColorEncoding::srgb);
  for (const Color3f& c : vertex_colors_from_texture(m)) {
    EXPECT_NEAR(c.r, 0.5029f, 1e-3f);
    EXPECT_NEAR(c.g, 1.0f, 1e-6f);
    EXPECT_NEAR(c.b, 0.0f, 1e-6f);
  }
}

}  // namespace
}  // namespace countershade
