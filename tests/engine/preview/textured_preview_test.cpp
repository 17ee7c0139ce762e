// Previews of textured results, with known answers: a flat 20 mm square whose vertices are
// 10 mm apart carries a checkerboard of 2.5 mm squares, detail that vertex colours cannot
// hold; the preview shows each square in its place, in its exact colour, with a boundary as
// sharp as one texel. Plain is the scan's texture under the print's light, enhanced the
// counter-shaded texture under the same light: at strength 0 they are the same picture.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include "engine/base/errors.h"
#include "engine/pipeline/enhance.h"
#include "engine/preview/preview.h"
#include "engine/preview/preview_inputs.h"
#include "engine/shading/texture_sampling.h"
#include "support/preview_test_support.h"
#include "support/textured_fixtures.h"

namespace countershade {
namespace {

using testing::checkerboard;
using testing::TexturedFixture;
using testing::uniform_result;

constexpr Rgb8 kRed{200, 40, 40}, kBlue{40, 40, 200};
constexpr double kSideMm = 20;
constexpr int kTexels = 64, kSquareTexels = 8;  // 8 x 8 squares of 2.5 mm, texels 0.3125 mm

/// A flat kSideMm square at z = 0, 2 x 2 cells (vertices 10 mm apart), UV = position / side.
TexturedMesh flat_square() {
  TexturedMesh m;
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i)
      m.mesh.positions.emplace_back(static_cast<float>(i * kSideMm / 2),
                                    static_cast<float>(j * kSideMm / 2), 0.0f);
  for (std::uint32_t j = 0; j < 2; ++j)
    for (std::uint32_t i = 0; i < 2; ++i) {
      const std::uint32_t v00 = j * 3 + i, v10 = v00 + 1, v01 = v00 + 3, v11 = v01 + 1;
      for (const Triangle& t : {Triangle{v00, v10, v11}, Triangle{v00, v11, v01}}) {
        m.mesh.triangles.push_back(t);
        std::array<TexCoord, 3> uv;
        for (std::size_t c = 0; c < 3; ++c) {
          const Vec3f& p = m.mesh.positions[t[c]];
          uv[c] = {static_cast<float>(p.x / kSideMm), static_cast<float>(p.y / kSideMm)};
        }
        m.corner_uv.push_back(uv);
        m.face_material.push_back(0);
      }
    }
  m.materials.push_back({"checker", {1, 1, 1}, 0});
  m.images.push_back({"checker.png", checkerboard(kTexels, kSquareTexels, kRed, kBlue)});
  return m;
}

/// The colour the checkerboard has at (x, y) mm: u = x / side, v = y / side, v = 0 the
/// image's bottom row.
Rgb8 checker_at(double x_mm, double y_mm) {
  const int col = static_cast<int>(x_mm / kSideMm * kTexels);
  const int row = static_cast<int>((1 - y_mm / kSideMm) * kTexels);
  return (col / kSquareTexels + row / kSquareTexels) % 2 == 0 ? kRed : kBlue;
}

/// A result of the flat square with uniform light, its texture as its scan's and, counter-
/// shaded, every texel's linear value times `gain`.
Result flat_result(float light, float gain) {
  const TexturedMesh square = flat_square();
  Result r = uniform_result(square.mesh, light);
  r.textured_mm = square;
  r.scan_images = square.images;
  for (Rgb8& t : r.textured_mm->images[0].pixels.pixels()) {
    auto shaded = [&](std::uint8_t c) {
      return encode_channel(decode_channel(c, ColorEncoding::srgb) * gain, ColorEncoding::srgb);
    };
    t = {shaded(t.r), shaded(t.g), shaded(t.b)};
  }
  r.params.base_color_from_scan = true;
  r.mesh_mm.colors = vertex_colors_from_texture(square);
  return r;
}

/// c's linear value times light, encoded again: what a texel of colour c shows under light.
Rgb8 under(Rgb8 c, float light) {
  auto channel = [&](std::uint8_t v) {
    return encode_channel(decode_channel(v, ColorEncoding::srgb) * light, ColorEncoding::srgb);
  };
  return {channel(c.r), channel(c.g), channel(c.b)};
}

/// The pixel that the point (x, y, 0) mm falls in, seen from the top.
std::pair<int, int> pixel_of(const PreviewFraming& f, double x_mm, double y_mm) {
  const Vec3d d = Vec3d{x_mm, y_mm, 0} - f.center_mm;
  return {static_cast<int>(std::floor(f.center_px_x + dot(d, f.right) * f.pixels_per_mm)),
          static_cast<int>(std::floor(f.center_px_y - dot(d, f.up) * f.pixels_per_mm))};
}

PreviewOptions top(PreviewKind kind, int size_px = 256) {
  PreviewOptions options;
  options.kind = kind;
  options.view = PreviewView::top();
  options.size_px = size_px;
  return options;
}

TEST(TexturedPreview, EverySquareOfAChequerFinerThanTheVerticesShowsInPlaceAndExact) {
  const Result r = flat_result(1.0f, 1.0f);
  const PreviewRenderer renderer(r.mesh_mm);
  const Image image = render_preview(renderer, r, top(PreviewKind::color));
  const PreviewFraming f = renderer.framing(PreviewView::top(), 256);
  const double square_mm = kSideMm * kSquareTexels / kTexels;
  for (int j = 0; j < kTexels / kSquareTexels; ++j)
    for (int i = 0; i < kTexels / kSquareTexels; ++i) {
      const double x = (i + 0.5) * square_mm, y = (j + 0.5) * square_mm;
      const auto [px, py] = pixel_of(f, x, y);
      EXPECT_EQ(image.at(px, py), checker_at(x, y)) << "square " << i << ", " << j;
    }
  // The same texture as vertex colours: every vertex sits where four squares meet, so the
  // whole square is one mixed colour, neither red nor blue anywhere.
  const Image by_vertex =
      renderer.render(preview_appearance(r, PreviewKind::color), PreviewView::top(), 256);
  for (int j = 0; j < 8; ++j) {
    const auto [px, py] = pixel_of(f, (j + 0.5) * square_mm, 0.5 * kSideMm);
    EXPECT_NE(by_vertex.at(px, py), kRed);
    EXPECT_NE(by_vertex.at(px, py), kBlue);
  }
}

TEST(TexturedPreview, ABoundaryBetweenSquaresIsAsSharpAsOneTexel) {
  const Result r = flat_result(1.0f, 1.0f);
  const PreviewRenderer renderer(r.mesh_mm);
  const Image image = render_preview(renderer, r, top(PreviewKind::color, 512));
  const PreviewFraming f = renderer.framing(PreviewView::top(), 512);
  // Along the row of pixels through the centres of the first squares of the middle row, from
  // the first square's centre to the fourth's: three boundaries, each crossed in pixels that
  // are neither colour over at most one texel (bilinear filtering) and a pixel.
  const double square_mm = kSideMm * kSquareTexels / kTexels, y = 4.5 * square_mm;
  const auto [x0, py] = pixel_of(f, 0.5 * square_mm, y);
  const auto [x1, unused] = pixel_of(f, 3.5 * square_mm, y);
  int mixed = 0, changes = 0;
  Rgb8 last = image.at(x0, py);
  for (int x = x0; x <= x1; ++x) {
    const Rgb8 p = image.at(x, py);
    if (p != kRed && p != kBlue) {
      ++mixed;
      continue;
    }
    changes += p != last;
    last = p;
  }
  EXPECT_EQ(changes, 3);
  const double texel_px = kSideMm / kTexels * f.pixels_per_mm;  // 6.8 px at 512
  EXPECT_LE(mixed, 3 * (std::ceil(texel_px) + 1));
  // Vertex colours could not: their vertices are 10 mm (about 218 px) apart.
  EXPECT_LT(3 * (std::ceil(texel_px) + 1), kSideMm / 2 * f.pixels_per_mm / 8);
}

TEST(TexturedPreview, PlainIsTheScanUnderTheLightAndEnhancedTheCounterShadedTexture) {
  // Light 0.8 everywhere; the counter-shaded texture is the scan's at half its linear value.
  const Result r = flat_result(0.8f, 0.5f);
  const PreviewRenderer renderer(r.mesh_mm);
  const PreviewFraming f = renderer.framing(PreviewView::top(), 256);
  const auto [px, py] = pixel_of(f, 1.25, 1.25);  // the centre of the bottom-left square
  const Rgb8 scan = checker_at(1.25, 1.25);
  const Rgb8 shaded = under(scan, 0.5f);
  EXPECT_EQ(render_preview(renderer, r, top(PreviewKind::plain)).at(px, py), under(scan, 0.8f));
  EXPECT_EQ(render_preview(renderer, r, top(PreviewKind::enhanced)).at(px, py),
            under(shaded, 0.8f));
  EXPECT_EQ(render_preview(renderer, r, top(PreviewKind::color)).at(px, py), shaded);
  Result dim = r;
  dim.ao.assign(dim.ao.size(), 0.25f);  // the opaque target: the scan under the irradiance
  EXPECT_EQ(render_preview(renderer, dim, top(PreviewKind::opaque)).at(px, py), under(scan, 0.25f));
}

TEST(TexturedPreview, AMaterialWithoutAnImageShowsItsVertexColours) {
  Result r = flat_result(1.0f, 1.0f);
  r.textured_mm->materials.push_back({"flat", {0.5f, 0.5f, 0.5f}, std::nullopt});
  r.textured_mm->face_material.assign(r.textured_mm->face_material.size(), 1);
  r.colors.assign(r.colors.size(), Color3f{0.25f, 0.5f, 0.75f});
  const PreviewRenderer renderer(r.mesh_mm);
  const PreviewFraming f = renderer.framing(PreviewView::top(), 128);
  const auto [px, py] = pixel_of(f, 10, 10);
  EXPECT_EQ(render_preview(renderer, r, top(PreviewKind::color, 128)).at(px, py),
            (Rgb8{64, 128, 191}));
}

TEST(TexturedPreview, AtStrengthZeroEnhancedIsPlainAndOtherwiseTheyDiffer) {
  // The bumpy square through the pipeline: its ridge shades it.
  const TexturedFixture fixture = TexturedFixture::bumpy_square(8);
  Params params;
  params.height_mm = 20;
  params.rays = 32;
  params.strength = 0;
  const Result flat = enhance(fixture.model, params);
  ASSERT_TRUE(flat.textured_mm);
  PreviewOptions options;
  options.size_px = 128;
  options.view = preview_view_from_string("0,1,-1");
  options.kind = PreviewKind::plain;
  const Image plain = render_preview(flat, options);
  options.kind = PreviewKind::enhanced;
  EXPECT_TRUE(render_preview(flat, options) == plain);

  params.strength = 1;
  const Result shaded = enhance(fixture.model, params);
  options.kind = PreviewKind::plain;
  EXPECT_TRUE(render_preview(shaded, options) == plain);  // the scan's texture, as before
  options.kind = PreviewKind::enhanced;
  EXPECT_FALSE(render_preview(shaded, options) == plain);
}

class TexturedPreviewInputs : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("countershade_textured_preview_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  static Result bumpy_result() {
    Params params;
    params.height_mm = 20;
    params.rays = 16;
    return enhance(TexturedFixture::bumpy_square(8, 2).model, params);
  }

  std::filesystem::path dir_;
};

TEST_F(TexturedPreviewInputs, StoredInputsRenderTheSamePicturesAsTheResult) {
  const Result r = bumpy_result();
  ASSERT_TRUE(r.textured_mm);
  const auto path = dir_ / "preview-inputs.ply";
  write_preview_inputs(path, r);
  ASSERT_TRUE(std::filesystem::exists(dir_ / "preview-inputs.texture"));
  const PreviewInputs in = read_preview_inputs(path);
  ASSERT_TRUE(in.texture);
  EXPECT_EQ(in.texture->shaded.corner_uv, r.textured_mm->corner_uv);
  EXPECT_EQ(in.texture->shaded.face_material, r.textured_mm->face_material);
  ASSERT_EQ(in.texture->scan_images.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_TRUE(in.texture->scan_images[i].pixels == r.scan_images[i].pixels) << i;
    EXPECT_TRUE(in.texture->shaded.images[i].pixels == r.textured_mm->images[i].pixels) << i;
  }
  const PreviewRenderer from_file(in.mesh_mm), from_memory(r.mesh_mm);
  for (const PreviewKind kind :
       {PreviewKind::plain, PreviewKind::enhanced, PreviewKind::opaque, PreviewKind::color}) {
    const PreviewOptions options = top(kind, 96);
    EXPECT_TRUE(render_preview(from_file, in, options) == render_preview(from_memory, r, options))
        << preview_kind_name(kind);
  }
}

TEST_F(TexturedPreviewInputs, AMissingCutOrForeignTextureFileIsAFormatErrorNamingIt) {
  const Result r = bumpy_result();
  const auto path = dir_ / "preview-inputs.ply";
  const auto texture = dir_ / "preview-inputs.texture";
  write_preview_inputs(path, r);
  const auto size = std::filesystem::file_size(texture);
  auto message_of = [&] {
    try {
      read_preview_inputs(path);
    } catch (const MeshFormatError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  std::filesystem::resize_file(texture, size / 2);
  EXPECT_NE(message_of().find("preview-inputs.texture"), std::string::npos) << message_of();
  EXPECT_NE(message_of().find("ends inside"), std::string::npos) << message_of();
  std::filesystem::remove(texture);
  EXPECT_NE(message_of().find("preview-inputs.texture it names is missing"), std::string::npos)
      << message_of();
  // Another job's texture file: of another mesh.
  Result other = uniform_result(flat_square().mesh);
  other.textured_mm = flat_square();
  other.scan_images = other.textured_mm->images;
  write_preview_inputs(dir_ / "other.ply", other);
  std::filesystem::rename(dir_ / "other.texture", texture);
  EXPECT_NE(message_of().find("made for a mesh of 9 vertices and 8 triangles"), std::string::npos)
      << message_of();
}

}  // namespace
}  // namespace countershade
