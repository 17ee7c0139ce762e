#include "engine/shading/texture_sampling.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>

namespace countershade {
namespace {

std::array<float, 256> srgb_table() {
  std::array<float, 256> table{};
  for (int i = 0; i < 256; ++i) {
    const double c = i / 255.0;
    table[static_cast<std::size_t>(i)] =
        static_cast<float>(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
  }
  return table;
}

const std::array<float, 256>& srgb_to_linear() {
  static const std::array<float, 256> table = srgb_table();
  return table;
}

/// The sRGB code of a linear value by the standard's formula, rounded to the nearest code.
std::uint8_t srgb_code(float linear) {
  const double c = std::clamp(static_cast<double>(linear), 0.0, 1.0);
  const double encoded = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
  return static_cast<std::uint8_t>(std::lround(std::clamp(encoded, 0.0, 1.0) * 255.0));
}

/// threshold[k] is the smallest float whose code is above k, found by bisection over the
/// ordered bit patterns of floats in [0, 1]: srgb_code is non-decreasing, so counting the
/// thresholds at or below a value gives exactly its code, in eight comparisons instead of a pow
/// (the texture step and previews encode every texel and sample).
std::array<float, 255> srgb_thresholds() {
  std::array<float, 255> threshold{};
  const auto bits = [](float f) { return std::bit_cast<std::uint32_t>(f); };
  for (int k = 0; k < 255; ++k) {
    std::uint32_t lo = bits(0.0f), hi = bits(1.0f);  // code(lo) <= k < code(hi)
    while (hi - lo > 1) {
      const std::uint32_t mid = lo + (hi - lo) / 2;
      (srgb_code(std::bit_cast<float>(mid)) > k ? hi : lo) = mid;
    }
    threshold[static_cast<std::size_t>(k)] = std::bit_cast<float>(hi);
  }
  return threshold;
}

int wrap(int i, int n) {
  const int r = i % n;
  return r < 0 ? r + n : r;
}

}  // namespace

float decode_channel(std::uint8_t value, ColorEncoding encoding) {
  return encoding == ColorEncoding::srgb ? srgb_to_linear()[value]
                                         : static_cast<float>(value) / 255.0f;
}

std::uint8_t encode_channel(float linear, ColorEncoding encoding) {
  if (encoding == ColorEncoding::linear) return to_byte(std::clamp(linear, 0.0f, 1.0f));
  if (!(linear > 0.0f)) return 0;  // also NaN
  static const std::array<float, 255> threshold = srgb_thresholds();
  return static_cast<std::uint8_t>(std::upper_bound(threshold.begin(), threshold.end(), linear) -
                                   threshold.begin());
}

Color3f sample_linear(const Image& image, ColorEncoding encoding, TexCoord uv) {
  if (image.empty()) return {};
  // Texel centres sit at half-integer UV positions; v = 0 is the bottom row.
  const double x = static_cast<double>(uv.u) * image.width() - 0.5;
  const double y = (1.0 - static_cast<double>(uv.v)) * image.height() - 0.5;
  const double fx = std::floor(x), fy = std::floor(y);
  const auto wx = static_cast<float>(x - fx), wy = static_cast<float>(y - fy);
  const int x0 = static_cast<int>(fx), y0 = static_cast<int>(fy);
  Color3f sum;
  for (int dy = 0; dy < 2; ++dy)
    for (int dx = 0; dx < 2; ++dx) {
      const float w = (dx ? wx : 1 - wx) * (dy ? wy : 1 - wy);
      const Rgb8& t = image.at(wrap(x0 + dx, image.width()), wrap(y0 + dy, image.height()));
      sum.r += w * decode_channel(t.r, encoding);
      sum.g += w * decode_channel(t.g, encoding);
      sum.b += w * decode_channel(t.b, encoding);
    }
  return sum;
}

std::vector<Color3f> vertex_colors_from_texture(const TexturedMesh& textured,
                                                std::span<const Image> images,
                                                SampledValues values) {
  const std::size_t n = textured.mesh.vertex_count();
  std::vector<Color3f> sum(n);
  std::vector<int> count(n, 0);
  // The encoding a vertex's colour is given back in: that of the last image sampled for it.
  std::vector<ColorEncoding> encoding(n, ColorEncoding::linear);
  for (std::size_t t = 0; t < textured.mesh.triangle_count(); ++t) {
    const TextureMaterial& material = textured.materials.at(textured.face_material[t]);
    for (std::size_t c = 0; c < 3; ++c) {
      Color3f colour = material.factor;
      if (material.image) {
        const TextureImage& source = textured.images[*material.image];
        const Image& image = images.empty() ? source.pixels : images[*material.image];
        const Color3f texel = sample_linear(image, source.encoding, textured.corner_uv[t][c]);
        colour = {colour.r * texel.r, colour.g * texel.g, colour.b * texel.b};
      }
      const std::uint32_t v = textured.mesh.triangles[t][c];
      if (material.image) encoding[v] = textured.images[*material.image].encoding;
      sum[v] = {sum[v].r + colour.r, sum[v].g + colour.g, sum[v].b + colour.b};
      ++count[v];
    }
  }
  const Color3f fallback =
      textured.materials.empty() ? Color3f{1, 1, 1} : textured.materials[0].factor;
  for (std::size_t v = 0; v < n; ++v) {
    if (count[v] == 0) {
      sum[v] = fallback;
    } else {
      const float k = 1.0f / static_cast<float>(count[v]);
      auto value = [&](float linear) {
        const float c = std::clamp(linear * k, 0.0f, 1.0f);
        if (values == SampledValues::linear) return c;
        return static_cast<float>(encode_channel(c, encoding[v])) / 255.0f;
      };
      sum[v] = {value(sum[v].r), value(sum[v].g), value(sum[v].b)};
    }
  }
  return sum;
}

}  // namespace countershade
