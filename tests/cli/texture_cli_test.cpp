// `countershade enhance` on textured scans, run as a process: the MTL and images are found
// beside the main file, the VRML refers to the PNG written beside it, the output says the
// texture's size in texels and mm per texel, a missing image exits 3 naming it, and Debian's
// assimp-testmodels (spider.obj with its JPEGs; BoxTextured as .gltf, .glb and embedded) run
// end to end when installed.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "engine/io/png_reader.h"
#include "support/cli_shell.h"
#include "support/test_dirs.h"
#include "support/textured_fixtures.h"

namespace countershade {
namespace {

namespace fs = std::filesystem;

using ::testing::HasSubstr;
using testing::read_text_file;

const fs::path kModels = "/usr/share/assimp/models";

class TextureCli : public testing::TempDirTest {
 protected:
  int run(const std::string& args) {
    const testing::CliOutcome o = testing::run_cli_shell(COUNTERSHADE_CLI, args, dir_);
    out_ = o.out;
    err_ = o.err;
    return o.exit_code;
  }
  std::string out_, err_;
};

TEST_F(TextureCli, EnhanceWritesTheTextureBesideTheVrmlAndSaysItsSize) {
  const fs::path obj = testing::TexturedFixture::bumpy_square().write_obj(dir_);
  const fs::path wrl = dir_ / "out.wrl";
  ASSERT_EQ(run("enhance " + obj.string() + " -o " + wrl.string() +
                " --scale 32 --rays 32 --report " + (dir_ / "r.json").string()),
            0)
      << err_;
  EXPECT_TRUE(fs::exists(dir_ / "out.png"));
  EXPECT_THAT(read_text_file(wrl), HasSubstr("url \"out.png\""));
  // 32 mm over 32 texels on the flat parts; the ridge adds a quarter to the area.
  EXPECT_THAT(out_, HasSubstr("texture " + (dir_ / "out.png").string() + ": 32 x 32 texels, 1.1"));
  const auto report = nlohmann::json::parse(read_text_file(dir_ / "r.json"));
  const double area_mm2 = report.at("estimate").at("area_mm2").get<double>();
  EXPECT_NEAR(report.at("texture").at("images").at(0).at("mm_per_texel").get<double>(),
              std::sqrt(area_mm2) / 32.0, 1e-6);
  EXPECT_EQ(report.at("params").at("base_color"), "scan");
  EXPECT_EQ(report.at("texture").at("images").at(0).at("width"), 32);
  EXPECT_EQ(report.at("input").at("format"), "obj");
}

TEST_F(TextureCli, AMissingImageExitsThreeNamingItAndTheMtlLine) {
  const fs::path obj = testing::TexturedFixture::bumpy_square().write_obj(dir_);
  fs::remove(dir_ / "checker0.png");
  EXPECT_EQ(run("enhance " + obj.string() + " -o " + (dir_ / "out.wrl").string()), 3);
  EXPECT_THAT(err_, HasSubstr("square.mtl:3: map_Kd of material 'checker0': image 'checker0.png'"));
  EXPECT_FALSE(fs::exists(dir_ / "out.wrl"));
  EXPECT_FALSE(fs::exists(dir_ / "out.png"));
}

TEST_F(TextureCli, SpiderObjRunsEndToEnd) {
  const fs::path spider = kModels / "OBJ/spider.obj";
  if (!fs::exists(spider))
    GTEST_SKIP() << spider << " is absent (Debian package assimp-testmodels)";
  ASSERT_EQ(run("enhance " + spider.string() + " -o " + (dir_ / "spider.wrl").string() +
                " --height-mm 50 --rays 32 --texel-mm 1"),
            0)
      << err_;
  // Five materials, one image each; one material has no faces, so four Shapes.
  for (int i = 1; i <= 5; ++i)
    EXPECT_TRUE(fs::exists(dir_ / ("spider_" + std::to_string(i) + ".png"))) << i;
  EXPECT_THAT(out_, HasSubstr("(from .\\SpiderTex.jpg)"));
  EXPECT_THAT(out_, HasSubstr("texture shading: "));
  EXPECT_THAT(out_, HasSubstr("shading points at most"));
  const std::string wrl = read_text_file(dir_ / "spider.wrl");
  EXPECT_THAT(wrl, HasSubstr("url \"spider_3.png\""));
}

TEST_F(TextureCli, BoxTexturedGivesOneTextureAsGltfGlbAndEmbedded) {
  const fs::path files[] = {kModels / "glTF2/BoxTextured-glTF/BoxTextured.gltf",
                            kModels / "glTF2/BoxTextured-glTF-Binary/BoxTextured.glb",
                            kModels / "glTF2/BoxTextured-glTF-Embedded/BoxTextured.gltf"};
  for (const fs::path& file : files)
    if (!fs::exists(file)) GTEST_SKIP() << file << " is absent (Debian package assimp-testmodels)";
  std::vector<Image> textures;
  for (std::size_t k = 0; k < 3; ++k) {
    const fs::path wrl = dir_ / ("box" + std::to_string(k) + ".wrl");
    // At the vertices' resolution: the formats are compared, not the shading (the texel
    // path's CLI run is the spider's).
    ASSERT_EQ(run("enhance " + files[k].string() + " -o " + wrl.string() +
                  " --height-mm 40 --texture-resolution vertex"),
              0)
        << files[k] << ": " << err_;
    textures.push_back(read_png(dir_ / ("box" + std::to_string(k) + ".png")));
  }
  EXPECT_TRUE(textures[1] == textures[0]) << "the .glb";
  EXPECT_TRUE(textures[2] == textures[0]) << "the embedded .gltf";
}

}  // namespace
}  // namespace countershade
