#include "engine/shading/texture_sampling.h"

#include <array>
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
  const double c = std::clamp(static_cast<double>(linear), 0.0, 1.0);
  if (encoding == ColorEncoding::linear) return to_byte(static_cast<float>(c));
  const double encoded = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
  return static_cast<std::uint8_t>(std::lround(std::clamp(encoded, 0.0, 1.0) * 255.0));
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
