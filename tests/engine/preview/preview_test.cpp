#include "engine/preview/preview.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stop_token>

#include "engine/base/errors.h"
#include "support/preview_test_support.h"

namespace countershade {
namespace {

using testing::make_icosphere;
using testing::uniform_result;

bool is_background(const Rgb8& p) {
  return p == kPreviewBackground;
}

std::size_t count_foreground(const Image& image, const PreviewFraming& f) {
  // Everything above the scale bar's band that is not background.
  std::size_t n = 0;
  for (int y = 0; y < f.scale_bar_y - 3 * f.scale_bar_thickness_px; ++y)
    for (int x = 0; x < image.width(); ++x) n += !is_background(image.at(x, y));
  return n;
}

/// Colours each vertex by the side of the part it is on: red for +X, green for +Y, blue for
/// +Z (relative to the centre), so views can be told apart and oriented.
std::vector<Color3f> side_colors(const TriangleMesh& mesh) {
  const BoundingBox box = bounding_box(mesh.positions);
  const Vec3d c = (box.min + box.max) * 0.5;
  std::vector<Color3f> colors;
  for (const Vec3f& p : mesh.positions)
    colors.push_back({p.x > c.x ? 1.0f : 0.0f, p.y > c.y ? 1.0f : 0.0f, p.z > c.z ? 1.0f : 0.0f});
  return colors;
}

TEST(PreviewParsing, KindsAndViewsByName) {
  for (const PreviewKind k :
       {PreviewKind::plain, PreviewKind::enhanced, PreviewKind::opaque, PreviewKind::color})
    EXPECT_EQ(preview_kind_from_string(preview_kind_name(k)), k);
  EXPECT_EQ(preview_view_from_string("front").direction, PreviewView::front().direction);
  EXPECT_EQ(preview_view_from_string("top").direction, (Vec3f{0, 0, -1}));
  EXPECT_EQ(preview_view_from_string("1,-2,0.5").direction, (Vec3f{1, -2, 0.5f}));
}

TEST(PreviewParsing, BadKindsAndViewsNameTheirKey) {
  for (const char* bad : {"", "blurred", "Plain"}) {
    try {
      preview_kind_from_string(bad);
      FAIL() << bad;
    } catch (const ParamError& e) {
      EXPECT_EQ(e.key(), "kind");
    }
  }
  for (const char* bad : {"", "bottom", "1,2", "1,2,3,4", "0,0,0", "a,b,c", "1,,2", "nan,0,0"}) {
    try {
      preview_view_from_string(bad);
      FAIL() << bad;
    } catch (const ParamError& e) {
      EXPECT_EQ(e.key(), "view") << bad;
    }
  }
}

TEST(PreviewFraming, SizeOutsideTheLimitsIsRefused) {
  const BoundingBox box{{0, 0, 0}, {10, 10, 10}};
  EXPECT_THROW(preview_framing(box, PreviewView::front(), 63), ParamError);
  EXPECT_THROW(preview_framing(box, PreviewView::front(), 2049), ParamError);
  EXPECT_NO_THROW(preview_framing(box, PreviewView::front(), 64));
  EXPECT_THROW(preview_framing(box, PreviewView{{0, 0, 0}}, 128), ParamError);
}

TEST(PreviewFraming, CameraAxesFollowTheDocumentedViews) {
  const BoundingBox box{{0, 0, 0}, {10, 20, 30}};
  const auto axes = [&](PreviewView v) { return preview_framing(box, v, 128); };
  EXPECT_EQ(axes(PreviewView::front()).right, (Vec3d{1, 0, 0}));
  EXPECT_EQ(axes(PreviewView::front()).up, (Vec3d{0, 0, 1}));
  EXPECT_EQ(axes(PreviewView::back()).right, (Vec3d{-1, 0, 0}));
  EXPECT_EQ(axes(PreviewView::left()).right, (Vec3d{0, -1, 0}));
  EXPECT_EQ(axes(PreviewView::right()).right, (Vec3d{0, 1, 0}));
  EXPECT_EQ(axes(PreviewView::top()).right, (Vec3d{1, 0, 0}));
  EXPECT_EQ(axes(PreviewView::top()).up, (Vec3d{0, 1, 0}));
  // Straight up from below: still a valid frame.
  const PreviewFraming below = axes(PreviewView{{0, 0, 1}});
  EXPECT_NEAR(dot(below.right, below.up), 0.0, 1e-12);
  EXPECT_NEAR(norm(below.right), 1.0, 1e-12);
}

TEST(Preview, RenderedSphereHasForegroundWhereThePartIsAndBackgroundAround) {
  const Result r = uniform_result(make_icosphere(10.0, 4));
  PreviewOptions options;
  options.kind = PreviewKind::plain;
  options.size_px = 256;
  const Image image = render_preview(r, options);
  ASSERT_EQ(image.width(), 256);
  ASSERT_EQ(image.height(), 256);

  const PreviewRenderer renderer(r.mesh_mm);
  const PreviewFraming f = renderer.framing(options.view, options.size_px);
  const int cx = static_cast<int>(f.center_px_x), cy = static_cast<int>(f.center_px_y);
  // Plain, fully lit, base 50 % grey: the centre shows 0.5 x 1.
  EXPECT_EQ(image.at(cx, cy), (Rgb8{128, 128, 128}));
  EXPECT_TRUE(is_background(image.at(2, 2)));
  EXPECT_TRUE(is_background(image.at(253, 2)));
  EXPECT_TRUE(is_background(image.at(253, 180)));
  // Just outside the sphere's outline, left and above.
  const double r_px = 10.0 * f.pixels_per_mm;
  EXPECT_TRUE(is_background(image.at(cx - static_cast<int>(r_px) - 3, cy)));
  EXPECT_TRUE(is_background(image.at(cx, cy - static_cast<int>(r_px) - 3)));
  // The disc's area, within the icosphere's faceting and the edge pixels.
  const double disc = std::numbers::pi * r_px * r_px;
  EXPECT_NEAR(static_cast<double>(count_foreground(image, f)), disc, 0.04 * disc);
}

TEST(Preview, ViewsDifferAndAreOrientedAsDocumented) {
  Result r = uniform_result(make_icosphere(10.0, 3));
  const std::vector<Color3f> colors = side_colors(r.mesh_mm);
  const PreviewRenderer renderer(r.mesh_mm);
  const int size = 128;
  const auto render = [&](PreviewView v) { return renderer.render(colors, v, size, 1); };
  const Image front = render(PreviewView::front()), back = render(PreviewView::back()),
              left = render(PreviewView::left()), right = render(PreviewView::right()),
              top = render(PreviewView::top());
  const Image* all[] = {&front, &back, &left, &right, &top};
  for (std::size_t i = 0; i < 5; ++i)
    for (std::size_t j = i + 1; j < 5; ++j) EXPECT_FALSE(*all[i] == *all[j]) << i << " " << j;

  const PreviewFraming f = renderer.framing(PreviewView::front(), size);
  const int cx = static_cast<int>(f.center_px_x), cy = static_cast<int>(f.center_px_y);
  const int d = static_cast<int>(5.0 * f.pixels_per_mm);  // 5 mm off the centre
  // front looks along +Y: +X right, +Z up, sees the -Y side (no green).
  EXPECT_EQ(front.at(cx + d, cy - d), (Rgb8{255, 0, 255}));
  EXPECT_EQ(front.at(cx - d, cy + d), (Rgb8{0, 0, 0}));
  // back: -X right, sees the +Y side.
  EXPECT_EQ(back.at(cx + d, cy - d), (Rgb8{0, 255, 255}));
  // left looks along +X: -Y right; sees the -X side.
  EXPECT_EQ(left.at(cx + d, cy - d), (Rgb8{0, 0, 255}));
  // right looks along -X: +Y right; sees the +X side.
  EXPECT_EQ(right.at(cx + d, cy - d), (Rgb8{255, 255, 255}));
  // top looks down: +X right, +Y up, sees the +Z side.
  EXPECT_EQ(top.at(cx + d, cy - d), (Rgb8{255, 255, 255}));
  EXPECT_EQ(top.at(cx - d, cy + d), (Rgb8{0, 0, 255}));
}

TEST(Preview, ScaleBarIsTenMillimetresAtTheViewScale) {
  // A sphere of 20 mm diameter: the bar must be half its width in the image.
  const Result r = uniform_result(make_icosphere(10.0, 5));
  for (const int size : {256, 512, 1024}) {
    PreviewOptions options;
    options.kind = PreviewKind::opaque;
    options.size_px = size;
    const Image image = render_preview(r, options);
    const PreviewFraming f = preview_framing(bounding_box(r.mesh_mm.positions), options.view, size);
    ASSERT_EQ(f.scale_bar_mm, 10.0);
    EXPECT_EQ(f.scale_bar_px, std::lround(10.0 * f.pixels_per_mm));

    // The bar's run of ink along its middle row, from its left end.
    const int y = f.scale_bar_y + f.scale_bar_thickness_px / 2;
    int x = f.scale_bar_x;
    EXPECT_FALSE(image.at(x - 1, y) == kPreviewInk);
    while (x < size && image.at(x, y) == kPreviewInk) ++x;
    const int bar = x - f.scale_bar_x;
    EXPECT_EQ(bar, f.scale_bar_px) << size;

    // The sphere's widest row of foreground, measured in the image.
    int widest = 0;
    for (int row = 0; row < f.scale_bar_y - 3 * f.scale_bar_thickness_px; ++row) {
      int n = 0;
      for (int col = 0; col < size; ++col) n += !is_background(image.at(col, row));
      widest = std::max(widest, n);
    }
    EXPECT_NEAR(bar, widest / 2.0, 2.0) << size;

    // Tick ends rise above the bar at both ends, not in the middle.
    const int above = f.scale_bar_y - f.scale_bar_thickness_px;
    EXPECT_EQ(image.at(f.scale_bar_x, above), kPreviewInk);
    EXPECT_EQ(image.at(f.scale_bar_x + bar - 1, above), kPreviewInk);
    EXPECT_FALSE(image.at(f.scale_bar_x + bar / 2, above) == kPreviewInk);
  }
}

TEST(Preview, ScaleBarFallsBackForTinyAndHugeParts) {
  const PreviewView front = PreviewView::front();
  const PreviewFraming tiny = preview_framing({{0, 0, 0}, {2, 2, 2}}, front, 512);
  EXPECT_EQ(tiny.scale_bar_mm, 1.0);
  EXPECT_EQ(tiny.scale_bar_px, std::lround(tiny.pixels_per_mm));
  const PreviewFraming huge = preview_framing({{0, 0, 0}, {203, 254, 204}}, front, 64);
  EXPECT_EQ(huge.scale_bar_mm, 50.0);
  EXPECT_LT(huge.scale_bar_px, 64);
  const PreviewFraming usual = preview_framing({{0, 0, 0}, {60, 50, 100}}, front, 512);
  EXPECT_EQ(usual.scale_bar_mm, 10.0);
}

TEST(Preview, ColorKindOfAUniformGreyResultIsUniformGrey) {
  const Result r = uniform_result(make_icosphere(10.0, 4), 0.7f);
  const PreviewRenderer renderer(r.mesh_mm);
  const std::vector<Color3f> colors = preview_appearance(r, PreviewKind::color);
  // One ray per pixel: each pixel is background, ink, or exactly the grey; unlit, so the
  // irradiance of 0.7 does not show.
  const Image image = renderer.render(colors, PreviewView::front(), 256, 1);
  std::size_t grey = 0;
  for (const Rgb8& p : image.pixels()) {
    if (p == Rgb8{128, 128, 128})
      ++grey;
    else
      EXPECT_TRUE(p == kPreviewBackground || p == kPreviewInk);
  }
  EXPECT_GT(grey, 10000u);
  // Supersampled, the grey is still exact away from the outline.
  const Image smooth = renderer.render(colors, PreviewView::top(), 256, 2);
  const PreviewFraming f = renderer.framing(PreviewView::top(), 256);
  const int cx = static_cast<int>(f.center_px_x), cy = static_cast<int>(f.center_px_y);
  for (int dy = -40; dy <= 40; ++dy)
    for (int dx = -40; dx <= 40; ++dx)
      ASSERT_EQ(smooth.at(cx + dx, cy + dy), (Rgb8{128, 128, 128})) << dx << " " << dy;
}

TEST(Preview, AppearanceOfEachKind) {
  const std::vector<float> ao{1.0f, 0.5f}, blurred{0.8f, 0.6f};
  const std::vector<Color3f> colors{{0.75f, 0.75f, 0.75f}, {0.25f, 0.5f, 1.0f}};
  const Color3f base{0.5f, 0.5f, 0.5f};
  const auto plain = preview_appearance(PreviewKind::plain, ao, blurred, colors, base);
  const auto enhanced = preview_appearance(PreviewKind::enhanced, ao, blurred, colors, base);
  const auto opaque = preview_appearance(PreviewKind::opaque, ao, blurred, colors, base);
  const auto color = preview_appearance(PreviewKind::color, ao, blurred, colors, base);
  EXPECT_FLOAT_EQ(plain[0].r, 0.4f);
  EXPECT_FLOAT_EQ(plain[1].g, 0.3f);
  EXPECT_FLOAT_EQ(enhanced[0].r, 0.6f);
  EXPECT_FLOAT_EQ(enhanced[1].b, 0.6f);
  EXPECT_FLOAT_EQ(opaque[0].r, 0.5f);
  EXPECT_FLOAT_EQ(opaque[1].r, 0.25f);
  EXPECT_EQ(color, colors);
  // The scan's colours as the base.
  const std::vector<Color3f> scan{{1, 0, 0}, {0, 1, 0}};
  const auto plain_scan = preview_appearance(PreviewKind::plain, ao, blurred, colors, base, scan);
  EXPECT_FLOAT_EQ(plain_scan[0].r, 0.8f);
  EXPECT_FLOAT_EQ(plain_scan[1].g, 0.6f);
  EXPECT_FLOAT_EQ(plain_scan[1].r, 0.0f);
  EXPECT_THROW(preview_appearance(PreviewKind::plain, ao, std::vector<float>{1}, colors, base),
               Error);
}

TEST(Preview, AJobsPreviewsShowItsGlowAsTheFidelityModelPredicts) {
  // plain = base x blurred x (1 + glow); the opaque target has no glow.
  Result r = uniform_result(make_icosphere(10.0, 2), 0.8f);
  r.glow.assign(r.blurred.size(), 0.0f);
  r.glow[0] = 0.25f;
  r.glow[1] = -0.5f;
  const auto plain = preview_appearance(r, PreviewKind::plain);
  const float base = r.params.base_color.r;
  EXPECT_FLOAT_EQ(plain[0].r, base * r.blurred[0] * 1.25f);
  EXPECT_FLOAT_EQ(plain[1].r, base * r.blurred[1] * 0.5f);
  EXPECT_FLOAT_EQ(plain[2].r, base * r.blurred[2]);
  const auto enhanced = preview_appearance(r, PreviewKind::enhanced);
  EXPECT_FLOAT_EQ(enhanced[0].g, r.colors[0].g * r.blurred[0] * 1.25f);
  EXPECT_FLOAT_EQ(preview_appearance(r, PreviewKind::opaque)[0].r, base * r.ao[0]);
}

TEST(Preview, PlainAndEnhancedAreTheSameImageWhenTheColoursAreTheBase) {
  Result r = uniform_result(make_icosphere(10.0, 3), 0.9f);
  for (std::size_t v = 0; v < r.blurred.size(); ++v)
    r.blurred[v] = 0.5f + 0.5f * (r.mesh_mm.positions[v].z / 20.0f);
  PreviewOptions options;
  options.size_px = 96;
  options.kind = PreviewKind::plain;
  const Image plain = render_preview(r, options);
  options.kind = PreviewKind::enhanced;
  EXPECT_TRUE(render_preview(r, options) == plain);
  options.kind = PreviewKind::opaque;
  EXPECT_FALSE(render_preview(r, options) == plain);
}

TEST(Preview, EveryViewAndSupersamplingRendersAtTheRequestedSize) {
  const Result r = uniform_result(make_icosphere(5.0, 2));
  const PreviewRenderer renderer(r.mesh_mm);
  const auto colors = preview_appearance(r, PreviewKind::enhanced);
  for (const int s : {1, 2, 4})
    for (const int size : {64, 65, 99}) {
      const Image image = renderer.render(colors, PreviewView{{1, 1, -1}}, size, s);
      EXPECT_EQ(image.width(), size);
      EXPECT_EQ(image.height(), size);
      EXPECT_GT(count_foreground(image, renderer.framing(PreviewView{{1, 1, -1}}, size)), 0u);
    }
  EXPECT_THROW(renderer.render(colors, PreviewView::front(), 128, 3), ParamError);
  EXPECT_THROW(renderer.render(std::vector<Color3f>(3), PreviewView::front(), 128), Error);
}

TEST(Preview, CancelledRenderThrows) {
  const Result r = uniform_result(make_icosphere(5.0, 2));
  std::stop_source stop;
  stop.request_stop();
  RunControl control;
  control.stop = stop.get_token();
  PreviewOptions options;
  EXPECT_THROW(render_preview(r, options, control), Canceled);
}

}  // namespace
}  // namespace countershade
