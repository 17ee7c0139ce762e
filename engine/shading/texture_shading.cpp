#include "engine/shading/texture_shading.h"

#include <algorithm>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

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

/// One triangle's UV image in texel coordinates (centres at integers: x = u w - 1/2,
/// y = (1 - v) h - 1/2), the rows and columns whose centres its box holds, and whether it is
/// drawn (false: zero UV area, or a box over four times the image).
struct UvTriangle {
  double px[3], py[3], area;
  int x_lo, x_hi, y_lo, y_hi;
  bool drawn;
};

UvTriangle uv_triangle(const std::array<TexCoord, 3>& uv, int width, int height) {
  UvTriangle t{};
  for (int k = 0; k < 3; ++k) {
    t.px[k] = static_cast<double>(uv[static_cast<std::size_t>(k)].u) * width - 0.5;
    t.py[k] = (1.0 - static_cast<double>(uv[static_cast<std::size_t>(k)].v)) * height - 0.5;
  }
  t.area = (t.px[1] - t.px[0]) * (t.py[2] - t.py[0]) - (t.px[2] - t.px[0]) * (t.py[1] - t.py[0]);
  if (!std::isfinite(t.area) || std::abs(t.area) < 1e-12) return t;
  const double x_lo = std::ceil(std::min({t.px[0], t.px[1], t.px[2]}));
  const double x_hi = std::floor(std::max({t.px[0], t.px[1], t.px[2]}));
  const double y_lo = std::ceil(std::min({t.py[0], t.py[1], t.py[2]}));
  const double y_hi = std::floor(std::max({t.py[0], t.py[1], t.py[2]}));
  const double box = (x_hi - x_lo + 1) * (y_hi - y_lo + 1);
  if (box > 4.0 * width * height + 16.0) return t;
  t.x_lo = static_cast<int>(x_lo);
  t.x_hi = static_cast<int>(x_hi);
  t.y_lo = static_cast<int>(y_lo);
  t.y_hi = static_cast<int>(y_hi);
  t.drawn = true;
  return t;
}

/// Adds the gain interpolated over one triangle to every texel whose centre its UV image
/// covers, in the image rows [row_lo, row_hi) (after wrapping) only.
void rasterise(const UvTriangle& t, const std::array<float, 3>& gain, int width, int height,
               int row_lo, int row_hi, GainAccumulator& acc) {
  constexpr double kInside = -1e-9;  // centres on a shared edge count for both triangles
  for (int y = t.y_lo; y <= t.y_hi; ++y) {
    const int row = wrap(y, height);
    if (row < row_lo || row >= row_hi) continue;
    for (int x = t.x_lo; x <= t.x_hi; ++x) {
      const double b1 =
          ((x - t.px[0]) * (t.py[2] - t.py[0]) - (t.px[2] - t.px[0]) * (y - t.py[0])) / t.area;
      const double b2 =
          ((t.px[1] - t.px[0]) * (y - t.py[0]) - (x - t.px[0]) * (t.py[1] - t.py[0])) / t.area;
      const double b0 = 1.0 - b1 - b2;
      if (b0 < kInside || b1 < kInside || b2 < kInside) continue;
      const std::size_t at = static_cast<std::size_t>(row) * width + wrap(x, width);
      acc.sum[at] += static_cast<float>(b0 * gain[0] + b1 * gain[1] + b2 * gain[2]);
      acc.weight[at] += 1.0f;
    }
  }
}

/// Rows of the image per band that one thread rasterises. Each texel is summed over its
/// triangles in triangle order within its band whatever the thread count, so the result is
/// the same for any.
constexpr int kBandRows = 32;

/// Per band of kBandRows image rows, the triangles (of those listed) whose rows reach into it,
/// in their order; `skipped` counts those not drawn. Each band's rasteriser works their UV
/// images out again: keeping them for every triangle would cost 80 bytes a triangle.
std::vector<std::vector<std::uint32_t>> band_lists(const TexturedMesh& textured,
                                                   std::span<const std::uint32_t> triangles,
                                                   int width, int height, std::size_t& skipped) {
  const int bands = (height + kBandRows - 1) / kBandRows;
  std::vector<std::vector<std::uint32_t>> lists(static_cast<std::size_t>(bands));
  std::vector<std::int64_t> last(static_cast<std::size_t>(bands), -1);
  for (const std::uint32_t t : triangles) {
    const UvTriangle u = uv_triangle(textured.corner_uv[t], width, height);
    if (!u.drawn) {
      ++skipped;
      continue;
    }
    if (u.y_hi - u.y_lo + 1 >= height) {
      for (auto& list : lists) list.push_back(t);
      continue;
    }
    // Step through the rows band by band; wrapped rows may come back to a band already seen.
    for (int y = u.y_lo; y <= u.y_hi;) {
      const int row = wrap(y, height);
      const auto band = static_cast<std::size_t>(row / kBandRows);
      if (last[band] != t) {
        lists[band].push_back(t);
        last[band] = t;
      }
      y += std::min(kBandRows - row % kBandRows, height - row);
    }
  }
  return lists;
}

/// Gives uncovered texels next to covered ones the mean gain of those neighbours, `rings` times.
void pad(GainAccumulator& acc, int width, int height, int rings) {
  for (int ring = 0; ring < rings; ++ring) {
    GainAccumulator next = acc;
    tbb::parallel_for(0, height, [&](int y) {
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
    });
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

namespace {

/// The images' counts of what shade_textures did, summed over rows.
struct TexelCounts {
  std::size_t shaded = 0, clamped = 0;
};

/// image multiplied by the factor f and the accumulated gains; what it counted.
TexelCounts apply_gains(const TextureImage& source, const GainAccumulator& gains, Color3f f,
                        Image& shaded) {
  const int width = source.pixels.width(), height = source.pixels.height();
  const bool unit_factor = f == Color3f{1, 1, 1};
  std::span<Rgb8> texels = shaded.pixels();
  return tbb::parallel_reduce(
      tbb::blocked_range<int>(0, height, 16), TexelCounts{},
      [&](const tbb::blocked_range<int>& rows, TexelCounts counts) {
        const auto begin = static_cast<std::size_t>(rows.begin()) * width;
        const auto end = static_cast<std::size_t>(rows.end()) * width;
        for (std::size_t at = begin; at < end; ++at) {
          const bool covered = gains.weight[at] > 0;
          const float g = covered ? gains.sum[at] / gains.weight[at] : 1.0f;
          counts.shaded += covered;
          if (g == 1.0f && unit_factor) continue;
          bool clamped = false;
          auto channel = [&](std::uint8_t value, float channel_factor) {
            const float v = decode_channel(value, source.encoding) * channel_factor * g;
            clamped = clamped || v < 0.0f || v > 1.0f;
            return encode_channel(v, source.encoding);
          };
          Rgb8& t = texels[at];
          t = {channel(t.r, f.r), channel(t.g, f.g), channel(t.b, f.b)};
          counts.clamped += clamped;
        }
        return counts;
      },
      [](TexelCounts a, TexelCounts b) {
        return TexelCounts{a.shaded + b.shaded, a.clamped + b.clamped};
      });
}

}  // namespace

TextureShading shade_textures(const TexturedMesh& textured, std::span<const float> vertex_gain,
                              const RunControl& control) {
  if (vertex_gain.size() != textured.mesh.vertex_count())
    throw Error("shade_textures: " + std::to_string(vertex_gain.size()) + " gains for " +
                std::to_string(textured.mesh.vertex_count()) + " vertices");
  TextureShading out;
  // Which factor each image is multiplied by: its first material's (one image shared by
  // materials of different factors keeps the first).
  std::vector<Color3f> factor(textured.images.size(), Color3f{1, 1, 1});
  std::vector<bool> factor_set(textured.images.size(), false);
  for (const TextureMaterial& m : textured.materials)
    if (m.image && !factor_set[*m.image]) {
      factor[*m.image] = m.factor;
      factor_set[*m.image] = true;
    }
  // Each image's triangles, in their order.
  std::vector<std::vector<std::uint32_t>> of_image(textured.images.size());
  for (std::size_t t = 0; t < textured.mesh.triangle_count(); ++t) {
    const TextureMaterial& material = textured.materials.at(textured.face_material[t]);
    if (material.image) of_image[*material.image].push_back(static_cast<std::uint32_t>(t));
  }
  control.checkpoint();
  for (std::size_t i = 0; i < textured.images.size(); ++i) {
    const TextureImage& source = textured.images[i];
    const int width = source.pixels.width(), height = source.pixels.height();
    const std::size_t texels = source.pixels.pixels().size();
    GainAccumulator gains{std::vector<float>(texels, 0.0f), std::vector<float>(texels, 0.0f)};
    const std::vector<std::vector<std::uint32_t>> bands =
        band_lists(textured, of_image[i], width, height, out.triangles_skipped);
    tbb::parallel_for(std::size_t{0}, bands.size(), [&](std::size_t band) {
      control.checkpoint();
      const int row_lo = static_cast<int>(band) * kBandRows;
      const int row_hi = std::min(height, row_lo + kBandRows);
      for (const std::uint32_t t : bands[band]) {
        const Triangle& tri = textured.mesh.triangles[t];
        const std::array<float, 3> g{vertex_gain[tri[0]], vertex_gain[tri[1]], vertex_gain[tri[2]]};
        rasterise(uv_triangle(textured.corner_uv[t], width, height), g, width, height, row_lo,
                  row_hi, gains);
      }
    });
    control.checkpoint();
    pad(gains, width, height, kTexturePaddingTexels);
    Image shaded = source.pixels;
    const TexelCounts counts = apply_gains(source, gains, factor[i], shaded);
    out.texels_shaded += counts.shaded;
    out.texels_clamped += counts.clamped;
    out.images.push_back(std::move(shaded));
  }
  return out;
}

}  // namespace countershade
