// Textured scans through the pipeline and the writers: a checkerboard survives read -> write
// texel for texel at strength 0 (VRML with ImageTexture, PNG beside it), several materials
// keep their own images, the same model as OBJ, PLY, glTF and GLB gives the same texture, the
// report's texel size is the surface's, a PLY gets the texture baked into vertex colours, and
// an explicit flat grey still gives vertex colours.
#include "engine/pipeline/texture_stage.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "engine/io/mesh_reader.h"
#include "engine/io/png_reader.h"
#include "engine/pipeline/enhance.h"
#include "support/cli_shell.h"
#include "support/test_dirs.h"
#include "support/textured_fixtures.h"

namespace countershade {
namespace {

using ::testing::HasSubstr;
using testing::TexturedFixture;

Params textured_params(double strength) {
  Params p;
  p.rays = 64;
  p.scale = 50.0;  // the unit square prints 50 mm wide
  p.strength = strength;
  return p;
}

class TextureStageTest : public testing::TempDirTest {};

TEST_F(TextureStageTest, ACheckerboardSurvivesReadAndWriteAtStrengthZero) {
  const TexturedFixture fixture = TexturedFixture::bumpy_square();
  const Result r = enhance_file(fixture.write_obj(dir_), textured_params(0.0));
  ASSERT_TRUE(r.textured_mm.has_value());
  EXPECT_TRUE(r.params.base_color_from_scan) << "the default for a textured input";
  write_result(dir_ / "out.wrl", r);
  EXPECT_TRUE(read_png(dir_ / "out.png") == fixture.model.images[0].pixels);
  const std::string wrl = testing::read_text_file(dir_ / "out.wrl");
  EXPECT_THAT(wrl, HasSubstr("texture ImageTexture { url \"out.png\" }"));
  EXPECT_THAT(wrl, HasSubstr("texCoord TextureCoordinate {"));
  EXPECT_THAT(wrl, HasSubstr("texCoordIndex ["));
  EXPECT_THAT(wrl, HasSubstr("50 50 0,")) << "millimetres";
  ASSERT_TRUE(r.report.texture.has_value());
  EXPECT_EQ(r.report.texture->texels_shaded, 32u * 32u);
  EXPECT_EQ(r.report.texture->texels_clamped, 0u);
}

TEST_F(TextureStageTest, SeveralMaterialsWriteOneImageEach) {
  const TexturedFixture fixture = TexturedFixture::bumpy_square(8, 2);
  const Result r = enhance_file(fixture.write_obj(dir_), textured_params(0.0));
  write_result(dir_ / "out.wrl", r);
  EXPECT_TRUE(read_png(dir_ / "out_1.png") == fixture.model.images[0].pixels);
  EXPECT_TRUE(read_png(dir_ / "out_2.png") == fixture.model.images[1].pixels);
  const std::string wrl = testing::read_text_file(dir_ / "out.wrl");
  EXPECT_THAT(wrl, HasSubstr("url \"out_1.png\""));
  EXPECT_THAT(wrl, HasSubstr("url \"out_2.png\""));
}

TEST_F(TextureStageTest, AtStrengthOneTheTextureChangesAndTexelsAreSizedInMm) {
  const TexturedFixture fixture = TexturedFixture::bumpy_square(16);
  const Result r = enhance_file(fixture.write_obj(dir_), textured_params(1.0));
  const Image& in = fixture.model.images[0].pixels;
  const Image& out = r.textured_mm->images[0].pixels;
  std::size_t changed = 0;
  for (std::size_t i = 0; i < in.pixels().size(); ++i)
    changed += !(in.pixels()[i] == out.pixels()[i]);
  EXPECT_GT(changed, in.pixels().size() / 4);
  // Texel size: 50 mm over 32 texels on the flat parts; the ridge adds area.
  const double mm = r.report.texture->images.at(0).mm_per_texel;
  EXPECT_NEAR(mm, std::sqrt(r.measures.area_mm2 / (32.0 * 32.0)), 1e-6);
  EXPECT_GT(mm, 50.0 / 32.0);
}

TEST_F(TextureStageTest, ObjPlyGltfAndGlbGiveTheSameTexture) {
  const TexturedFixture fixture = TexturedFixture::bumpy_square(16);
  const std::filesystem::path files[] = {fixture.write_obj(dir_), fixture.write_ply(dir_),
                                         fixture.write_gltf(dir_), fixture.write_glb(dir_)};
  const Result reference = enhance_file(files[0], textured_params(1.0));
  const Image& want = reference.textured_mm->images[0].pixels;
  for (const auto& file : files) {
    SCOPED_TRACE(file.filename().string());
    const Result r = enhance_file(file, textured_params(1.0));
    const Image& got = r.textured_mm->images[0].pixels;
    ASSERT_EQ(got.width(), want.width());
    int worst = 0;
    for (std::size_t i = 0; i < got.pixels().size(); ++i) {
      const Rgb8 a = got.pixels()[i], b = want.pixels()[i];
      worst = std::max({worst, std::abs(a.r - b.r), std::abs(a.g - b.g), std::abs(a.b - b.b)});
    }
    // Vertex order may differ between readers, and with it the occlusion rays' rotation.
    EXPECT_LE(worst, 2) << "largest 8-bit difference";
  }
}

TEST_F(TextureStageTest, APlyOutputBakesTheTextureIntoVertexColours) {
  TexturedFixture fixture = TexturedFixture::bumpy_square();
  fixture.model.images[0].pixels = Image(32, 32, Rgb8{200, 100, 50});
  const Result r = enhance_file(fixture.write_obj(dir_), textured_params(0.0));
  write_result(dir_ / "out.ply", r);
  const ReadResult back = read_mesh(dir_ / "out.ply");
  ASSERT_EQ(back.mesh.colors.size(), back.mesh.vertex_count());
  for (const Color3f& c : back.mesh.colors) {
    EXPECT_NEAR(c.r, 200 / 255.0f, 1e-6f);
    EXPECT_NEAR(c.g, 100 / 255.0f, 1e-6f);
    EXPECT_NEAR(c.b, 50 / 255.0f, 1e-6f);
  }
}

TEST_F(TextureStageTest, AnExplicitGreyGivesVertexColoursInstead) {
  Params p = textured_params(1.0);
  p.base_color_given = true;
  const Result r = enhance_file(TexturedFixture::bumpy_square().write_obj(dir_), p);
  EXPECT_FALSE(r.textured_mm.has_value());
  EXPECT_FALSE(r.report.texture.has_value());
  write_result(dir_ / "out.wrl", r);
  EXPECT_THAT(testing::read_text_file(dir_ / "out.wrl"), HasSubstr("colorPerVertex TRUE"));
  EXPECT_FALSE(std::filesystem::exists(dir_ / "out.png"));
}

TEST(TextureFiles, OneImageTakesTheOutputsNameSeveralAreNumbered) {
  EXPECT_EQ(texture_files("/a/bust.wrl", 1), std::vector<std::filesystem::path>{"/a/bust.png"});
  EXPECT_EQ(texture_files("bust.wrl", 2),
            (std::vector<std::filesystem::path>{"bust_1.png", "bust_2.png"}));
}

}  // namespace
}  // namespace countershade
