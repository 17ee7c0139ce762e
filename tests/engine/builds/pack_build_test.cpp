// The shared front door of packing: what it writes, and the server's rule of one build per call
// (max_builds = 1: the first build written, the count of builds needed reported).
#include "engine/builds/pack_build.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "support/test_dirs.h"
#include "support/test_meshes.h"

namespace countershade {
namespace {

using testing::make_box;

PackPart box(const std::string& name, float x, float y, float z) {
  PackPart part{name, make_box({0, 0, 0}, {x, y, z})};
  part.mesh_mm.colors.assign(part.mesh_mm.vertex_count(), {0.2f, 0.4f, 0.6f});
  return part;
}

class PackBuild : public testing::TempDirTest {};

TEST_F(PackBuild, WritesTheBuildItsPicturesAndTheReport) {
  const std::vector<PackPart> parts = {box("a", 40, 30, 20), box("b", 50, 50, 50)};
  PackOutputs outputs;
  outputs.build = dir_ / "build.wrl";
  outputs.top_picture = dir_ / "top.png";
  outputs.front_picture = dir_ / "front.png";
  outputs.report = dir_ / "report.json";
  const PackBuildResult result = pack_build(parts, {}, 0.102, outputs);
  EXPECT_EQ(result.files,
            (std::vector<std::filesystem::path>{dir_ / "build.wrl", dir_ / "top.png",
                                                dir_ / "front.png", dir_ / "report.json"}));
  for (const auto& file : result.files) EXPECT_TRUE(std::filesystem::exists(file)) << file;
  EXPECT_EQ(result.report["builds_needed"], 1);
  const nlohmann::json& build = result.report["builds"][0];
  EXPECT_EQ(build["layers"], 491);  // ceil(50 / 0.102)
  // One by one: 491 + ceil(20 / 0.102) = 491 + 197 layers, and two dryings.
  EXPECT_EQ(build["one_by_one"]["layers"], 491 + 197);
  EXPECT_NEAR(build["one_by_one"]["print_minutes"].get<double>(), (491 + 197) / 3.3, 1e-9);
  EXPECT_DOUBLE_EQ(build["one_by_one"]["drying_minutes"].get<double>(), 180.0);
}

TEST_F(PackBuild, WithOneBuildAtMostTheRestIsLeftOverAndCounted) {
  // Two parts taller than half the volume and wider than half the bed: one build each.
  const std::vector<PackPart> parts = {box("a", 150, 200, 150), box("b", 150, 200, 150)};
  PackOutputs outputs;
  outputs.build = dir_ / "build.wrl";
  outputs.max_builds = 1;
  const PackBuildResult result = pack_build(parts, {}, 0.102, outputs);
  ASSERT_EQ(result.packing.builds.size(), 2u);
  EXPECT_EQ(result.report["builds_needed"], 2);
  ASSERT_EQ(result.report["builds"].size(), 1u);
  EXPECT_EQ(result.report["builds"][0]["file"], (dir_ / "build.wrl").string());  // no number
  EXPECT_EQ(result.files, std::vector<std::filesystem::path>{dir_ / "build.wrl"});
  EXPECT_FALSE(std::filesystem::exists(dir_ / "build-2.wrl"));
}

TEST_F(PackBuild, ALayerThePrinterCannotPrintIsRefusedBeforePacking) {
  const std::vector<PackPart> parts = {box("a", 10, 10, 10)};
  PackOutputs outputs;
  outputs.build = dir_ / "build.wrl";
  EXPECT_THROW(pack_build(parts, {}, 0.5, outputs), ParamError);
  EXPECT_FALSE(std::filesystem::exists(dir_ / "build.wrl"));
}

}  // namespace
}  // namespace countershade
