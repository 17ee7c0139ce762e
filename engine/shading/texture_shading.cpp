#include "engine/shading/texture_shading.h"

#include <algorithm>
#include <cmath>

#include "engine/base/errors.h"
#include "engine/shading/texture_sampling.h"

namespace countershade {
namespace {

/// counter_shade's colour is clamp(c x g); with c = 2^-10 the clamp bites only for g outside
/// [0, 1024] and dividing by c is exact, so g comes out of the one implementation of the three
/// amplitudes instead of a copy of it.
constexpr float kProbeColor = 1.0f / 1024.0f;

/// Per texel of one image: the sum of interpolated gains and how many triangles gave one.
struct GainAccumulator {
  std::vector<float> sum;
  std::vector<float> weight;
};

int wrap(int i, int n) {
  const int r = i % n;
  return r < 0 ? r + n : r;
}

/// Adds the gain interpolated over one triangle to every texel whose centre its UV image
/// covers. Returns false when the triangle was skipped.
bool rasterise(const std::array<TexCoord, 3>& uv, const std::array<float, 3>& gain, int width,
               int height, GainAccumulator& acc) {
  // Texel centres at integer positions: x = u w - 1/2, y = (1 - v) h - 1/2.
  double px[3], py[3];
  for (int k = 0; k < 3; ++k) {
    px[k] = static_cast<double>(uv[static_cast<std::size_t>(k)].u) * width - 0.5;
    py[k] = (1.0 - static_cast<double>(uv[static_cast<std::size_t>(k)].v)) * height - 0.5;
  }
  const double area = (px[1] - px[0]) * (py[2] - py[0]) - (px[2] - px[0]) * (py[1] - py[0]);
  if (!std::isfinite(area) || std::abs(area) < 1e-12) return false;
  const double x_lo = std::ceil(std::min({px[0], px[1], px[2]}));
  const double x_hi = std::floor(std::max({px[0], px[1], px[2]}));
  const double y_lo = std::ceil(std::min({py[0], py[1], py[2]}));
  const double y_hi = std::floor(std::max({py[0], py[1], py[2]}));
  const double box = (x_hi - x_lo + 1) * (y_hi - y_lo + 1);
  if (box > 4.0 * width * height + 16.0) return false;
  constexpr double kInside = -1e-9;  // centres on a shared edge count for both triangles
  for (auto y = static_cast<int>(y_lo); y <= static_cast<int>(y_hi); ++y)
    for (auto x = static_cast<int>(x_lo); x <= static_cast<int>(x_hi); ++x) {
      const double b1 = ((x - px[0]) * (py[2] - py[0]) - (px[2] - px[0]) * (y - py[0])) / area;
      const double b2 = ((px[1] - px[0]) * (y - py[0]) - (x - px[0]) * (py[1] - py[0])) / area;
      const double b0 = 1.0 - b1 - b2;
      if (b0 < kInside || b1 < kInside || b2 < kInside) continue;
      const std::size_t at = static_cast<std::size_t>(wrap(y, height)) * width + wrap(x, width);
      acc.sum[at] += static_cast<float>(b0 * gain[0] + b1 * gain[1] + b2 * gain[2]);
      acc.weight[at] += 1.0f;
    }
  return true;
}

/// Gives uncovered texels next to covered ones the mean gain of those neighbours, `rings` times.
void pad(GainAccumulator& acc, int width, int height, int rings) {
  for (int ring = 0; ring < rings; ++ring) {
    GainAccumulator next = acc;
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) {
        const std::size_t at = static_cast<std::size_t>(y) * width + x;
        if (acc.weight[at] > 0) continue;
        float sum = 0, count = 0;
        for (const auto& [dx, dy] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
          const int nx = x + dx, ny = y + dy;
          if (nx < 0 || ny < 0 || nx >= width || ny >= height) continue;
          const std::size_t n = static_cast<std::size_t>(ny) * width + nx;
          if (acc.weight[n] > 0) {
            sum += acc.sum[n] / acc.weight[n];
            count += 1;
          }
        }
        if (count > 0) {
          next.sum[at] = sum / count;
          next.weight[at] = 1;
        }
      }
    acc = std::move(next);
  }
}

}  // namespace

std::vector<float> shading_gain(std::span<const float> ao, std::span<const float> shading,
                                const ShadingOptions& options) {
  ShadingOptions probe = options;
  probe.base_colors = {};
  probe.base_color = {kProbeColor, kProbeColor, kProbeColor};
  const CounterShade shade = counter_shade(ao, shading, probe);
  std::vector<float> gain(shade.colors.size());
  for (std::size_t i = 0; i < gain.size(); ++i) gain[i] = shade.colors[i].r / kProbeColor;
  return gain;
}

TextureShading shade_textures(const TexturedMesh& textured, std::span<const float> vertex_gain) {
  if (vertex_gain.size() != textured.mesh.vertex_count())
    throw Error("shade_textures: " + std::to_string(vertex_gain.size()) + " gains for " +
                std::to_string(textured.mesh.vertex_count()) + " vertices");
  TextureShading out;
  std::vector<GainAccumulator> gains(textured.images.size());
  for (std::size_t i = 0; i < textured.images.size(); ++i) {
    const std::size_t texels = textured.images[i].pixels.pixels().size();
    gains[i] = {std::vector<float>(texels, 0.0f), std::vector<float>(texels, 0.0f)};
  }
  // Which factor each image is multiplied by: its first material's (one image shared by
  // materials of different factors keeps the first).
  std::vector<Color3f> factor(textured.images.size(), Color3f{1, 1, 1});
  std::vector<bool> factor_set(textured.images.size(), false);
  for (const TextureMaterial& m : textured.materials)
    if (m.image && !factor_set[*m.image]) {
      factor[*m.image] = m.factor;
      factor_set[*m.image] = true;
    }
  for (std::size_t t = 0; t < textured.mesh.triangle_count(); ++t) {
    const TextureMaterial& material = textured.materials.at(textured.face_material[t]);
    if (!material.image) continue;
    const Image& image = textured.images[*material.image].pixels;
    const Triangle& tri = textured.mesh.triangles[t];
    const std::array<float, 3> g{vertex_gain[tri[0]], vertex_gain[tri[1]], vertex_gain[tri[2]]};
    if (!rasterise(textured.corner_uv[t], g, image.width(), image.height(), gains[*material.image]))
      ++out.triangles_skipped;
  }
  for (std::size_t i = 0; i < textured.images.size(); ++i) {
    const TextureImage& source = textured.images[i];
    const int width = source.pixels.width(), height = source.pixels.height();
    pad(gains[i], width, height, kTexturePaddingTexels);
    Image shaded = source.pixels;
    const Color3f f = factor[i];
    const bool unit_factor = f == Color3f{1, 1, 1};
    std::span<Rgb8> texels = shaded.pixels();
    for (std::size_t at = 0; at < texels.size(); ++at) {
      const bool covered = gains[i].weight[at] > 0;
      const float g = covered ? gains[i].sum[at] / gains[i].weight[at] : 1.0f;
      out.texels_shaded += covered;
      if (g == 1.0f && unit_factor) continue;
      bool clamped = false;
      auto channel = [&](std::uint8_t value, float channel_factor) {
        const float v = decode_channel(value, source.encoding) * channel_factor * g;
        clamped = clamped || v < 0.0f || v > 1.0f;
        return encode_channel(v, source.encoding);
      };
      Rgb8& t = texels[at];
      t = {channel(t.r, f.r), channel(t.g, f.g), channel(t.b, f.b)};
      out.texels_clamped += clamped;
    }
    out.images.push_back(std::move(shaded));
  }
  return out;
}

}  // namespace countershade
