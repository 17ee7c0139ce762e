// `countershade pack` run as a process: one VRML build with a Shape per part, the build report,
// more builds when needed, and the errors.
#include <gtest/gtest.h>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/io/mesh_writer.h"
#include "engine/preview/preview.h"
#include "support/cli_shell.h"
#include "support/preview_test_support.h"
#include "support/test_dirs.h"
#include "support/test_meshes.h"

namespace countershade {
namespace {

namespace fs = std::filesystem;

using testing::read_text_file;

std::size_t occurrences(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

class PackCli : public testing::TempDirTest {
 protected:
  /// A coloured box as enhance would have written it (PLY in mm, one colour per vertex).
  std::string box(const std::string& name, float x, float y, float z, Color3f color) {
    const TriangleMesh m = testing::make_box({0, 0, 0}, {x, y, z});
    const std::vector<Color3f> colors(m.vertex_count(), color);
    write_ply(dir_ / name, m, colors);
    return (dir_ / name).string();
  }

  int run(const std::string& args) {
    testing::CliOutcome o = testing::run_cli_shell(COUNTERSHADE_CLI, args, dir_);
    out_ = std::move(o.out);
    err_ = std::move(o.err);
    return o.exit_code;
  }

  /// Packs a red 40 x 30 x 20 box (a.ply) and a blue 50 mm cube (b.ply) into `build` with a
  /// report (build.json); returns pack's exit code.
  int pack_two_boxes(const char* build) {
    const std::string a = box("a.ply", 40, 30, 20, {1, 0, 0});
    const std::string b = box("b.ply", 50, 50, 50, {0, 0, 1});
    return run("pack " + a + " " + b + " -o " + path(build) + " --report " + path("build.json") +
               " --quiet");
  }

  std::string path(const char* name) const { return (dir_ / name).string(); }
  std::string out_, err_;
};

TEST_F(PackCli, TwoPartsMakeOneVrmlBuildAndAReport) {
  ASSERT_EQ(pack_two_boxes("build.wrl"), 0) << err_;
  const std::string vrml = read_text_file(dir_ / "build.wrl");
  EXPECT_EQ(vrml.rfind("#VRML V2.0 utf8\n", 0), 0u);
  EXPECT_EQ(occurrences(vrml, "Shape {"), 2u);
  EXPECT_NE(vrml.find("1 0 0,"), std::string::npos);  // each part keeps its own colours
  EXPECT_NE(vrml.find("0 0 1,"), std::string::npos);

  const nlohmann::json report = nlohmann::json::parse(read_text_file(dir_ / "build.json"));
  EXPECT_EQ(report["printer"], "z450");
  EXPECT_EQ(report["gap_mm"], 2.0);
  ASSERT_EQ(report["builds"].size(), 1u);
  const nlohmann::json& build = report["builds"][0];
  EXPECT_EQ(build["file"], path("build.wrl"));
  EXPECT_DOUBLE_EQ(build["height_mm"].get<double>(), 50.0);  // the taller part; side by side
  EXPECT_EQ(build["layers"], 491);                           // ceil(50 / 0.102)
  EXPECT_NEAR(build["print_minutes"]["nominal"].get<double>(), 491 / 3.3, 1e-9);
  EXPECT_DOUBLE_EQ(build["drying_minutes"].get<double>(), 90.0);
  // Both boxes lie on voxel boundaries: their volumes are exact.
  EXPECT_NEAR(build["parts_volume_cm3"].get<double>(), (40 * 30 * 20 + 50 * 50 * 50) / 1000.0,
              1e-9);
  EXPECT_NEAR(build["packing_density"].get<double>(),
              (40.0 * 30 * 20 + 50.0 * 50 * 50) / (203.0 * 254 * 50), 1e-9);
  ASSERT_EQ(build["parts"].size(), 2u);
  EXPECT_EQ(build["parts"][0]["file"], path("b.ply"));  // larger first
  EXPECT_EQ(build["parts"][1]["file"], path("a.ply"));
  EXPECT_TRUE(out_.empty()) << out_;
}

// VRML parts (the format pack itself writes) pack exactly as the same parts in PLY: the same
// placements and report, the same build file byte for byte (with colours PLY's 8 bits hold).
TEST_F(PackCli, VrmlPartsPackLikeTheSamePartsInPly) {
  std::vector<TriangleMesh> meshes = {testing::make_box({0, 0, 0}, {40, 30, 20}),
                                      testing::make_icosphere(17.5, 3),
                                      testing::make_box({5, 5, 5}, {15, 75, 12.5f})};
  std::string ply_args, wrl_args;
  for (std::size_t m = 0; m < meshes.size(); ++m) {
    // 8-bit exact colours: PLY keeps 8 bits a channel, VRML every float.
    std::vector<Color3f> colors;
    for (std::size_t v = 0; v < meshes[m].vertex_count(); ++v)
      colors.push_back({static_cast<float>(v % 7 * 36) / 255.0f,
                        static_cast<float>(m * 85) / 255.0f, 64 / 255.0f});
    const std::string name = "part" + std::to_string(m);
    write_ply(dir_ / (name + ".ply"), meshes[m], colors);
    write_vrml(dir_ / (name + ".wrl"), meshes[m], colors);
    ply_args += path((name + ".ply").c_str()) + " ";
    wrl_args += path((name + ".wrl").c_str()) + " ";
  }
  ASSERT_EQ(run("pack " + ply_args + "-o " + path("from-ply.wrl") + " --report " +
                path("from-ply.json") + " --quiet"),
            0)
      << err_;
  ASSERT_EQ(run("pack " + wrl_args + "-o " + path("from-wrl.wrl") + " --report " +
                path("from-wrl.json") + " --quiet"),
            0)
      << err_;
  EXPECT_TRUE(read_text_file(dir_ / "from-wrl.wrl") == read_text_file(dir_ / "from-ply.wrl"));
  const nlohmann::json from_ply = nlohmann::json::parse(read_text_file(dir_ / "from-ply.json"));
  const nlohmann::json from_wrl = nlohmann::json::parse(read_text_file(dir_ / "from-wrl.json"));
  ASSERT_EQ(from_wrl["builds"].size(), 1u);
  const nlohmann::json& a = from_ply["builds"][0];
  const nlohmann::json& b = from_wrl["builds"][0];
  EXPECT_EQ(b["height_mm"], a["height_mm"]);
  EXPECT_EQ(b["packing_density"], a["packing_density"]);
  ASSERT_EQ(b["parts"].size(), 3u);
  for (std::size_t p = 0; p < 3; ++p) {
    EXPECT_EQ(b["parts"][p]["rotation_deg"], a["parts"][p]["rotation_deg"]) << p;
    EXPECT_EQ(b["parts"][p]["offset_mm"], a["parts"][p]["offset_mm"]) << p;
    std::string name = a["parts"][p]["file"].get<std::string>();
    name.replace(name.size() - 3, 3, "wrl");
    EXPECT_EQ(b["parts"][p]["file"], name) << p;
  }
}

// --rotate free: a 280 mm bar fits the Z450's bed only at a slant (60 degrees, see
// build_packer_test); the report gives the turn and the step.
TEST_F(PackCli, FreeTurnsFitABarAtASlantAndTheReportSaysSo) {
  const std::string bar = box("bar.ply", 280, 8, 8, {0.5f, 0.5f, 0.5f});
  EXPECT_EQ(run("pack " + bar + " -o " + path("quarter.wrl") + " --quiet"), 4);
  ASSERT_EQ(run("pack " + bar + " -o " + path("free.wrl") + " --rotate free --report " +
                path("free.json") + " --quiet"),
            0)
      << err_;
  const nlohmann::json report = nlohmann::json::parse(read_text_file(dir_ / "free.json"));
  EXPECT_EQ(report["rotate"], "free");
  EXPECT_EQ(report["rotate_step_deg"], 15);
  const int deg = report["builds"][0]["parts"][0]["rotation_deg"].get<int>();
  EXPECT_TRUE(deg == 60 || deg == 120 || deg == 240 || deg == 300) << deg;
  ASSERT_EQ(run("pack " + bar + " -o " + path("step.wrl") +
                " --rotate free --rotate-step-deg 30 "
                "--report " +
                path("step.json") + " --quiet"),
            0)
      << err_;
  EXPECT_EQ(nlohmann::json::parse(read_text_file(dir_ / "step.json"))["rotate_step_deg"], 30);
}

TEST_F(PackCli, ABuildAs3mf) {
  // The package's contents (an object and a build item per part, their colours) are checked in
  // tests/engine/io/threemf_writer_test.cpp; here, that -o BUILD.3mf writes one.
  ASSERT_EQ(pack_two_boxes("build.3mf"), 0) << err_;
  const std::string zip = read_text_file(dir_ / "build.3mf");
  EXPECT_EQ(zip.substr(0, 4), std::string("PK\x03\x04", 4));
  EXPECT_NE(zip.find("3D/3dmodel.model"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir_ / "build.wrl"));
  const nlohmann::json report = nlohmann::json::parse(read_text_file(dir_ / "build.json"));
  EXPECT_EQ(report["builds"][0]["file"], path("build.3mf"));
  EXPECT_EQ(report["builds"][0]["parts"].size(), 2u);
}

TEST_F(PackCli, PartsThatNeedSeveralBuildsAreNumberedAndSaidSo) {
  const std::string big = box("big.ply", 150, 150, 150, {0.5f, 0.5f, 0.5f});
  ASSERT_EQ(run("pack " + big + " " + big + " -o " + path("build.wrl")), 0) << err_;
  EXPECT_TRUE(fs::exists(dir_ / "build-1.wrl"));
  EXPECT_TRUE(fs::exists(dir_ / "build-2.wrl"));
  EXPECT_FALSE(fs::exists(dir_ / "build.wrl"));
  EXPECT_NE(out_.find("the 2 parts need 2 builds"), std::string::npos) << out_;
  EXPECT_NE(out_.find("wrote " + path("build-2.wrl") + ": 1 parts, 150.0 mm high"),
            std::string::npos)
      << out_;
}

// The operator's pictures: the build from above and from the front, one pair per build, the
// parts drawn over the preview's background.
TEST_F(PackCli, PicturesShowEachBuildFromAboveAndTheFront) {
  const std::string big = box("big.ply", 150, 150, 150, {0.9f, 0.2f, 0.2f});
  ASSERT_EQ(run("pack " + big + " " + big + " -o " + path("build.wrl") + " --preview " +
                path("top.png") + " --preview-side " + path("side.png") + " --quiet"),
            0)
      << err_;
  for (const char* name : {"top-1.png", "top-2.png", "side-1.png", "side-2.png"}) {
    const std::string bytes = read_text_file(dir_ / name);
    const auto image = testing::decode_png(std::as_bytes(std::span(bytes.data(), bytes.size())));
    ASSERT_TRUE(image.has_value()) << name;
    EXPECT_EQ(image->width(), 768);
    const Rgb8 middle = image->at(384, 384);
    EXPECT_FALSE(middle == kPreviewBackground) << name;
    EXPECT_GT(middle.r, middle.g) << name;  // the part's own red, lit
    EXPECT_TRUE(image->at(2, 2) == kPreviewBackground) << name;
  }
  EXPECT_EQ(run("pack " + big + " -o " + path("b.wrl") + " --preview " + path("top.jpg")), 2);
  EXPECT_NE(err_.find("the picture must end in .png"), std::string::npos) << err_;
}

TEST_F(PackCli, APartTooLargeForTheBuildIsExitFourNamingIt) {
  const std::string bar = box("bar.ply", 240, 230, 20, {0.5f, 0.5f, 0.5f});
  EXPECT_EQ(run("pack " + bar + " -o " + path("build.wrl") + " --quiet"), 4);
  EXPECT_NE(err_.find("part 1 (" + bar + ", 240 x 230 x 20 mm) does not fit"), std::string::npos)
      << err_;
  EXPECT_FALSE(fs::exists(dir_ / "build.wrl"));
}

TEST_F(PackCli, BadFlagsAreUsageErrors) {
  const std::string a = box("a.ply", 10, 10, 10, {0.5f, 0.5f, 0.5f});
  EXPECT_EQ(run("pack " + a + " -o " + path("build.ply")), 2);
  EXPECT_NE(err_.find("the build must end in .wrl or .3mf"), std::string::npos) << err_;
  EXPECT_EQ(run("pack " + a + " -o " + path("b.wrl") + " --rotate any"), 2);
  EXPECT_NE(err_.find("--rotate any: must be none, quarter or free"), std::string::npos) << err_;
  EXPECT_EQ(run("pack " + a + " -o " + path("b.wrl") + " --rotate-step-deg 15"), 2);
  EXPECT_NE(err_.find("only with --rotate free"), std::string::npos) << err_;
  EXPECT_EQ(run("pack " + a + " -o " + path("b.wrl") + " --rotate free --rotate-step-deg 7.5"), 2);
  EXPECT_NE(err_.find("a whole number of degrees"), std::string::npos) << err_;
  EXPECT_EQ(run("pack " + a + " -o " + path("b.wrl") + " --rotate free --rotate-step-deg 40"), 2);
  EXPECT_NE(err_.find("rotate_step_deg"), std::string::npos) << err_;
  EXPECT_EQ(run("pack " + a + " -o " + path("b.wrl") + " --gap-mm 21"), 2);
  EXPECT_NE(err_.find("gap_mm"), std::string::npos) << err_;
  EXPECT_EQ(run("pack " + a + " -o " + path("b.wrl") + " --layer-mm 0.2"), 2);
  EXPECT_EQ(run("pack -o " + path("b.wrl")), 2);
  EXPECT_EQ(run("pack " + path("missing.ply") + " -o " + path("b.wrl")), 3);
  EXPECT_FALSE(fs::exists(dir_ / "b.wrl"));
}

}  // namespace
}  // namespace countershade
