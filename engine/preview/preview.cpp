#include "engine/preview/preview.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <limits>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "engine/base/errors.h"
#include "engine/base/thread_budget.h"
#include "engine/shading/convexity_glow.h"

namespace countershade {
namespace {

// Layout as fractions of the image side: an outer margin, and a band under the part for the
// scale bar and its label.
constexpr double kMarginFraction = 0.06;
constexpr double kBarBandFraction = 0.10;
// The bar falls back from 10 mm when it would take more than this share of the width, or be
// shorter than this many pixels.
constexpr double kBarMaxFraction = 0.45;
constexpr double kBarMinPx = 8;

// A tiny bitmap font, 5 rows high, for the scale bar's label: only the glyphs it needs.
struct Glyph {
  char c;
  int width;
  std::array<const char*, 5> rows;
};
constexpr Glyph kGlyphs[] = {
    {'1', 3, {" X ", "XX ", " X ", " X ", "XXX"}},
    {'5', 3, {"XXX", "X  ", "XXX", "  X", "XXX"}},
    {'c', 3, {"   ", "XXX", "X  ", "X  ", "XXX"}},
    {'m', 5, {"     ", "XXXX ", "X X X", "X X X", "X X X"}},
    {' ', 2, {"  ", "  ", "  ", "  ", "  "}},
};

const Glyph* find_glyph(char c) {
  for (const Glyph& g : kGlyphs)
    if (g.c == c) return &g;
  return nullptr;
}

void fill_rect(Image& image, int x0, int y0, int x1, int y1, Rgb8 color) {
  x0 = std::max(x0, 0);
  y0 = std::max(y0, 0);
  x1 = std::min(x1, image.width());
  y1 = std::min(y1, image.height());
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) image.at(x, y) = color;
}

/// Draws text with its top-left corner at (x, y), each font pixel a scale x scale square.
void draw_text(Image& image, std::string_view text, int x, int y, int scale, Rgb8 color) {
  for (char c : text) {
    const Glyph* g = find_glyph(c);
    if (!g) continue;
    for (int row = 0; row < 5; ++row)
      for (int col = 0; col < g->width; ++col)
        if (g->rows[static_cast<std::size_t>(row)][col] == 'X')
          fill_rect(image, x + col * scale, y + row * scale, x + (col + 1) * scale,
                    y + (row + 1) * scale, color);
    x += (g->width + 1) * scale;
  }
}

std::string bar_label(double bar_mm) {
  if (bar_mm >= 10) return std::to_string(static_cast<int>(bar_mm / 10)) + " cm";
  return std::to_string(static_cast<int>(bar_mm)) + " mm";
}

/// A bar of exactly scale_bar_px columns with tick ends rising from it, and its label.
void draw_scale_bar(Image& image, const PreviewFraming& f) {
  const int t = f.scale_bar_thickness_px;
  const int x0 = f.scale_bar_x, x1 = f.scale_bar_x + f.scale_bar_px;
  const int y0 = f.scale_bar_y, y1 = f.scale_bar_y + t;
  fill_rect(image, x0, y0, x1, y1, kPreviewInk);
  fill_rect(image, x0, y0 - 2 * t, std::min(x0 + t, x1), y1, kPreviewInk);
  fill_rect(image, std::max(x1 - t, x0), y0 - 2 * t, x1, y1, kPreviewInk);
  const int scale = std::max(1, static_cast<int>(std::lround(image.width() / 256.0)));
  const int text_y = y1 - 5 * scale;
  draw_text(image, bar_label(f.scale_bar_mm), x1 + 3 * t, text_y, scale, kPreviewInk);
}

Color3f operator*(const Color3f& c, float s) {
  return {c.r * s, c.g * s, c.b * s};
}
Color3f operator+(const Color3f& a, const Color3f& b) {
  return {a.r + b.r, a.g + b.g, a.b + b.b};
}
Color3f operator-(const Color3f& a, const Color3f& b) {
  return {a.r - b.r, a.g - b.g, a.b - b.b};
}
Color3f clamped(const Color3f& c) {
  return {std::clamp(c.r, 0.0f, 1.0f), std::clamp(c.g, 0.0f, 1.0f), std::clamp(c.b, 0.0f, 1.0f)};
}

void check_size(std::size_t got, std::size_t want, const char* what) {
  if (got != want)
    throw Error(std::string("preview: ") + what + " has " + std::to_string(got) + " values for " +
                std::to_string(want) + " vertices");
}

Vec3d unit_direction(const Vec3f& direction) {
  const Vec3d d(direction);
  const double n = norm(d);
  if (!std::isfinite(n) || n < 1e-12)
    throw ParamError("view", "the viewing direction must be a non-zero, finite vector");
  return d / n;
}

/// The picture of the scene's mesh, each sample that hits triangle t at Embree's barycentrics
/// (u, v) coloured shade(t, u, v) (displayed values in [0, 1]), the rest background; the
/// samples of a pixel averaged.
template <typename Shade>
Image render_samples(const RayScene& scene, const BoundingBox& box, const Shade& shade,
                     const PreviewView& view, int size_px, int supersampling,
                     const RunControl& control) {
  if (supersampling != 1 && supersampling != 2 && supersampling != 4)
    throw ParamError("supersampling", "must be 1, 2 or 4");
  const PreviewFraming f = preview_framing(box, view, size_px);
  const int s = supersampling;
  const int samples = size_px * s;  // per axis
  constexpr int tile = 4;           // 4 x 4 samples: one 16-ray packet
  const int tiles = (samples + tile - 1) / tile;
  const Color3f background{kPreviewBackground.r / 255.0f, kPreviewBackground.g / 255.0f,
                           kPreviewBackground.b / 255.0f};
  // Rays start outside the bounding box, so every ray segment [0, inf) sees the whole part.
  const Vec3d back_off = f.forward * (norm(box.size()) + 1.0);
  const float inv_samples = 1.0f / static_cast<float>(s * s);

  Image image(size_px, size_px, kPreviewBackground);
  const int rows_per_tile_row = tile / s;  // pixel rows a row of tiles covers exactly
  with_thread_budget(control.threads, [&] {
    tbb::parallel_for(tbb::blocked_range<int>(0, tiles), [&](const tbb::blocked_range<int>& r) {
      std::vector<Color3f> sums(static_cast<std::size_t>(rows_per_tile_row) * size_px);
      RTCIntersectContext context;
      for (int ty = r.begin(); ty < r.end(); ++ty) {
        if (control.stop_requested()) return;
        std::fill(sums.begin(), sums.end(), Color3f{});
        for (int tx = 0; tx < tiles; ++tx) {
          alignas(64) RTCRayHit16 packet;
          alignas(64) int valid[16];
          for (int k = 0; k < 16; ++k) {
            const int sx = tx * tile + k % tile, sy = ty * tile + k / tile;
            valid[k] = sx < samples && sy < samples ? -1 : 0;
            const double px = (sx + 0.5) / s, py = (sy + 0.5) / s;
            const Vec3d o = f.center_mm + f.right * ((px - f.center_px_x) / f.pixels_per_mm) +
                            f.up * ((f.center_px_y - py) / f.pixels_per_mm) - back_off;
            packet.ray.org_x[k] = static_cast<float>(o.x);
            packet.ray.org_y[k] = static_cast<float>(o.y);
            packet.ray.org_z[k] = static_cast<float>(o.z);
            packet.ray.dir_x[k] = static_cast<float>(f.forward.x);
            packet.ray.dir_y[k] = static_cast<float>(f.forward.y);
            packet.ray.dir_z[k] = static_cast<float>(f.forward.z);
            packet.ray.tnear[k] = 0.0f;
            packet.ray.tfar[k] = std::numeric_limits<float>::infinity();
            packet.ray.time[k] = 0.0f;
            packet.ray.mask[k] = ~0u;
            packet.ray.id[k] = static_cast<unsigned>(k);
            packet.ray.flags[k] = 0;
            packet.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
            packet.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
          }
          rtcInitIntersectContext(&context);
          context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;  // parallel primary rays
          rtcIntersect16(valid, scene.handle(), &context, &packet);

          for (int k = 0; k < 16; ++k) {
            if (!valid[k]) continue;
            const int sx = tx * tile + k % tile, sy = ty * tile + k / tile;
            Color3f c = background;
            if (packet.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID)
              c = shade(packet.hit.primID[k], packet.hit.u[k], packet.hit.v[k]);
            Color3f& sum = sums[static_cast<std::size_t>((sy - ty * tile) / s) * size_px + sx / s];
            sum = sum + c;
          }
        }
        for (int row = 0; row < rows_per_tile_row; ++row) {
          const int y = ty * rows_per_tile_row + row;
          if (y >= size_px) break;
          for (int x = 0; x < size_px; ++x) {
            const Color3f c = sums[static_cast<std::size_t>(row) * size_px + x] * inv_samples;
            image.at(x, y) = {to_byte(c.r), to_byte(c.g), to_byte(c.b)};
          }
        }
      }
    });
  });
  control.checkpoint();
  draw_scale_bar(image, f);
  return image;
}

}  // namespace

PreviewKind preview_kind_from_string(std::string_view name) {
  if (name == "plain") return PreviewKind::plain;
  if (name == "enhanced") return PreviewKind::enhanced;
  if (name == "opaque") return PreviewKind::opaque;
  if (name == "color") return PreviewKind::color;
  throw ParamError("kind", "'" + std::string(name) +
                               "' is not a preview kind (plain, enhanced, opaque or color)");
}

std::string_view preview_kind_name(PreviewKind kind) {
  switch (kind) {
    case PreviewKind::plain:
      return "plain";
    case PreviewKind::enhanced:
      return "enhanced";
    case PreviewKind::opaque:
      return "opaque";
    case PreviewKind::color:
      return "color";
  }
  return "unknown";
}

PreviewView preview_view_from_string(std::string_view text) {
  if (text == "front") return PreviewView::front();
  if (text == "back") return PreviewView::back();
  if (text == "left") return PreviewView::left();
  if (text == "right") return PreviewView::right();
  if (text == "top") return PreviewView::top();
  // Otherwise exactly three comma-separated numbers.
  Vec3f d;
  const char* p = text.data();
  const char* const end = text.data() + text.size();
  for (int i = 0; i < 3; ++i) {
    const auto [next, ec] = std::from_chars(p, end, d[i]);
    const bool separator_ok = i < 2 ? next != end && *next == ',' : next == end;
    if (ec != std::errc() || !separator_ok)
      throw ParamError("view", "'" + std::string(text) +
                                   "' is not a view (front, back, left, right, top or x,y,z)");
    p = next + 1;
  }
  unit_direction(d);  // refuses a zero direction here, where the text is known
  return {d};
}

PreviewFraming preview_framing(const BoundingBox& box_mm, const PreviewView& view, int size_px) {
  if (size_px < PreviewOptions::kMinSizePx || size_px > PreviewOptions::kMaxSizePx)
    throw ParamError("size", std::to_string(size_px) + " px is outside " +
                                 std::to_string(PreviewOptions::kMinSizePx) + " .. " +
                                 std::to_string(PreviewOptions::kMaxSizePx));
  PreviewFraming f;
  f.forward = unit_direction(view.direction);
  // +Z projected is up, unless the camera looks (almost) straight up or down.
  Vec3d up_hint{0, 0, 1};
  if (norm(cross(f.forward, up_hint)) < 1e-6) up_hint = {0, 1, 0};
  f.right = normalized(cross(f.forward, up_hint));
  f.up = cross(f.right, f.forward);
  f.center_mm = (box_mm.min + box_mm.max) * 0.5;

  // Half extents of the box's projection, which is symmetric about the centre.
  double half_u = 0, half_v = 0;
  for (int corner = 0; corner < 8; ++corner) {
    const Vec3d c{corner & 1 ? box_mm.max.x : box_mm.min.x,
                  corner & 2 ? box_mm.max.y : box_mm.min.y,
                  corner & 4 ? box_mm.max.z : box_mm.min.z};
    half_u = std::max(half_u, std::abs(dot(c - f.center_mm, f.right)));
    half_v = std::max(half_v, std::abs(dot(c - f.center_mm, f.up)));
  }
  const double size = size_px;
  const double margin = std::round(kMarginFraction * size);
  const double band = std::round(kBarBandFraction * size);
  const double width = size - 2 * margin, height = size - 2 * margin - band;
  constexpr double tiny = 1e-9;
  f.pixels_per_mm =
      std::min(width / std::max(2 * half_u, tiny), height / std::max(2 * half_v, tiny));
  f.center_px_x = size / 2;
  f.center_px_y = margin + height / 2;

  f.scale_bar_mm = 10;
  if (10 * f.pixels_per_mm > kBarMaxFraction * size)
    f.scale_bar_mm = 1;
  else if (10 * f.pixels_per_mm < kBarMinPx)
    f.scale_bar_mm = 50;
  f.scale_bar_px = std::max(1, static_cast<int>(std::lround(f.scale_bar_mm * f.pixels_per_mm)));
  f.scale_bar_thickness_px = std::max(2, static_cast<int>(std::lround(size / 170)));
  f.scale_bar_x = static_cast<int>(margin);
  f.scale_bar_y = size_px - static_cast<int>(margin) - f.scale_bar_thickness_px;
  return f;
}

std::vector<Color3f> preview_appearance(PreviewKind kind, std::span<const float> ao,
                                        std::span<const float> print_shading,
                                        std::span<const Color3f> colors, Color3f base_color,
                                        std::span<const Color3f> base_colors) {
  const std::size_t n = colors.size();
  const auto base = [&](std::size_t v) {
    return base_colors.empty() ? base_color : base_colors[v];
  };
  if (!base_colors.empty()) check_size(base_colors.size(), n, "base_colors");
  if (kind != PreviewKind::color)
    check_size(kind == PreviewKind::opaque ? ao.size() : print_shading.size(), n,
               kind == PreviewKind::opaque ? "ao" : "print_shading");
  std::vector<Color3f> out(n);
  for (std::size_t v = 0; v < n; ++v) {
    switch (kind) {
      case PreviewKind::plain:
        out[v] = base(v) * print_shading[v];
        break;
      case PreviewKind::enhanced:
        out[v] = colors[v] * print_shading[v];
        break;
      case PreviewKind::opaque:
        out[v] = base(v) * ao[v];
        break;
      case PreviewKind::color:
        out[v] = colors[v];
        break;
    }
    out[v] = clamped(out[v]);
  }
  return out;
}

std::vector<Color3f> preview_appearance(const Result& result, PreviewKind kind) {
  const std::span<const Color3f> base_colors = result.params.base_color_from_scan
                                                   ? std::span<const Color3f>(result.mesh_mm.colors)
                                                   : std::span<const Color3f>();
  return preview_appearance(kind, result.ao, print_shading(result.blurred, result.glow),
                            result.colors, result.params.base_color, base_colors);
}

TexturedAppearance textured_appearance(PreviewKind kind, const TexturedMesh& shaded,
                                       std::span<const TextureImage> scan_images,
                                       std::span<const float> ao,
                                       std::span<const float> print_shading,
                                       std::vector<Color3f> vertex_colors) {
  TexturedAppearance a;
  a.uvs = &shaded;
  const bool scan = kind == PreviewKind::plain || kind == PreviewKind::opaque;
  a.images = scan ? scan_images : std::span<const TextureImage>(shaded.images);
  a.times_factor = scan;
  switch (kind) {
    case PreviewKind::plain:
    case PreviewKind::enhanced:
      a.light.assign(print_shading.begin(), print_shading.end());
      break;
    case PreviewKind::opaque:
      a.light.assign(ao.begin(), ao.end());
      break;
    case PreviewKind::color:
      a.light.assign(vertex_colors.size(), 1.0f);
      break;
  }
  a.vertex_colors = std::move(vertex_colors);
  return a;
}

TexturedAppearance textured_appearance(const Result& result, PreviewKind kind) {
  if (!result.textured_mm) throw Error("textured_appearance: the result has no texture");
  return textured_appearance(kind, *result.textured_mm, result.scan_images, result.ao,
                             print_shading(result.blurred, result.glow, result.thin),
                             preview_appearance(result, kind));
}

PreviewRenderer::PreviewRenderer(const TriangleMesh& mesh_mm)
    : mesh_(mesh_mm),
      scene_(shared_ray_device(), mesh_mm.positions, mesh_mm.triangles),
      box_(bounding_box(mesh_mm.positions)) {}

PreviewFraming PreviewRenderer::framing(const PreviewView& view, int size_px) const {
  return preview_framing(box_, view, size_px);
}

Image PreviewRenderer::render(std::span<const Color3f> vertex_colors, const PreviewView& view,
                              int size_px, int supersampling, const RunControl& control) const {
  check_size(vertex_colors.size(), mesh_.vertex_count(), "vertex_colors");
  // Embree's barycentrics: the hit is (1 - u - v) p0 + u p1 + v p2. Written as
  // c0 + u (c1 - c0) + v (c2 - c0), so a uniform colour stays exactly uniform.
  const auto shade = [&](unsigned triangle, float u, float v) {
    const Triangle& t = mesh_.triangles[triangle];
    const Color3f& c0 = vertex_colors[t[0]];
    return c0 + (vertex_colors[t[1]] - c0) * u + (vertex_colors[t[2]] - c0) * v;
  };
  return render_samples(scene_, box_, shade, view, size_px, supersampling, control);
}

Image PreviewRenderer::render(const TexturedAppearance& appearance, const PreviewView& view,
                              int size_px, int supersampling, const RunControl& control) const {
  check_textured_appearance(appearance, mesh_.vertex_count(), mesh_.triangle_count());
  const auto shade = [&](unsigned triangle, float u, float v) {
    return textured_color(appearance, mesh_.triangles, triangle, u, v);
  };
  return render_samples(scene_, box_, shade, view, size_px, supersampling, control);
}

Image render_preview(const PreviewRenderer& renderer, const Result& result,
                     const PreviewOptions& options, const RunControl& control) {
  if (result.textured_mm)
    return renderer.render(textured_appearance(result, options.kind), options.view, options.size_px,
                           options.supersampling, control);
  return renderer.render(preview_appearance(result, options.kind), options.view, options.size_px,
                         options.supersampling, control);
}

Image render_preview(const Result& result, const PreviewOptions& options,
                     const RunControl& control) {
  const PreviewRenderer renderer(result.mesh_mm);
  return render_preview(renderer, result, options, control);
}

}  // namespace countershade
