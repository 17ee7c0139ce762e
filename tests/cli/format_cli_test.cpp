// `countershade enhance`'s output formats, run as a process: -o's extension picks the format
// (.3mf a ZIP package with the model part, .obj `v x y z r g b` lines), --format must agree
// with it, an -o without an extension gets the format's, and an unknown extension or format is
// a usage error (exit 2) that writes nothing. The files' contents are checked in
// tests/engine/io (threemf_writer_test, obj_writer_test); here, that the command wires them.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "support/cli_shell.h"
#include "support/io_test_support.h"
#include "support/test_dirs.h"
#include "support/test_meshes.h"
#include "support/textured_fixtures.h"

namespace countershade {
namespace {

namespace fs = std::filesystem;

using ::testing::HasSubstr;
using testing::read_text_file;

class FormatCli : public testing::TempDirTest {
 protected:
  void SetUp() override {
    TempDirTest::SetUp();
    ball_ = dir_ / "ball.obj";
    std::ofstream out(ball_);
    for (const auto& p : ball_mesh_.positions)
      out << "v " << p.x << ' ' << p.y << ' ' << p.z << '\n';
    for (const auto& t : ball_mesh_.triangles)
      out << "f " << t[0] + 1 << ' ' << t[1] + 1 << ' ' << t[2] + 1 << '\n';
  }
  int run(const std::string& args) {
    const testing::CliOutcome o = testing::run_cli_shell(COUNTERSHADE_CLI, args, dir_);
    out_ = o.out;
    err_ = o.err;
    return o.exit_code;
  }
  /// Entries of the folder other than the input and the captured output.
  std::vector<std::string> written() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) {
      const std::string name = e.path().filename().string();
      if (name != "ball.obj" && name != "out" && name != "err") names.push_back(name);
    }
    return names;
  }
  std::string enhance(const std::string& output, const std::string& more = "") {
    return "enhance " + ball_.string() + " -o " + (dir_ / output).string() +
           " --height-mm 30 --rays 16 " + more;
  }

  const TriangleMesh ball_mesh_ = testing::make_icosphere(1.0, 2);
  fs::path ball_;
  std::string out_, err_;
};

TEST_F(FormatCli, ThreemfByExtension) {
  ASSERT_EQ(run(enhance("ball.3mf")), 0) << err_;
  EXPECT_THAT(out_, HasSubstr("wrote " + (dir_ / "ball.3mf").string()));
  const std::string zip = read_text_file(dir_ / "ball.3mf");
  EXPECT_EQ(zip.substr(0, 4), std::string("PK\x03\x04", 4));
  EXPECT_THAT(zip, HasSubstr("3D/3dmodel.model"));
  EXPECT_THAT(written(), ::testing::ElementsAre("ball.3mf"));
}

TEST_F(FormatCli, ObjByExtensionAndByAgreeingFormat) {
  ASSERT_EQ(run(enhance("ball.obj.out.obj", "--format obj")), 0) << err_;
  EXPECT_EQ(testing::coloured_obj_vertices(read_text_file(dir_ / "ball.obj.out.obj")),
            ball_mesh_.vertex_count());
}

TEST_F(FormatCli, NoExtensionTakesTheFormatsExtension) {
  ASSERT_EQ(run(enhance("result", "--format 3mf")), 0) << err_;
  EXPECT_TRUE(fs::exists(dir_ / "result.3mf"));
  EXPECT_THAT(out_, HasSubstr("wrote " + (dir_ / "result.3mf").string()));
  EXPECT_THAT(written(), ::testing::ElementsAre("result.3mf"));
}

TEST_F(FormatCli, DisagreeingUnknownOrMissingFormatsAreUsageErrorsThatWriteNothing) {
  EXPECT_EQ(run(enhance("ball.wrl", "--format ply")), 2);
  EXPECT_THAT(err_, HasSubstr("--format ply"));
  EXPECT_THAT(err_, HasSubstr("disagrees"));
  EXPECT_EQ(run(enhance("ball.stl")), 2);
  EXPECT_THAT(err_, HasSubstr("'.stl'"));
  EXPECT_EQ(run(enhance("ball.3mf", "--format stl")), 2);
  EXPECT_THAT(err_, HasSubstr("--format stl"));
  EXPECT_TRUE(written().empty());
}

// With neither an extension nor --format, the printer profile's first format: VRML for the
// Z450 (the default), 3MF for the HP Jet Fusion 580.
TEST_F(FormatCli, NoExtensionNorFormatTakesThePrintersPreferredFormat) {
  ASSERT_EQ(run(enhance("for-z450")), 0) << err_;
  EXPECT_TRUE(fs::exists(dir_ / "for-z450.wrl"));
  ASSERT_EQ(run(enhance("for-hp", "--printer-model hp-jet-fusion-580")), 0) << err_;
  EXPECT_TRUE(fs::exists(dir_ / "for-hp.3mf"));
  EXPECT_THAT(written(), ::testing::UnorderedElementsAre("for-z450.wrl", "for-hp.3mf"));
}

TEST_F(FormatCli, TexturedScanAsThreemfCarriesItsTexture) {
  const fs::path obj = testing::TexturedFixture::bumpy_square().write_obj(dir_);
  const fs::path out = dir_ / "square.3mf";
  ASSERT_EQ(run("enhance " + obj.string() + " -o " + out.string() + " --scale 32 --rays 32"), 0)
      << err_;
  EXPECT_THAT(out_, HasSubstr("texture 1 inside " + out.string() + ": 32 x 32 texels"));
  EXPECT_THAT(read_text_file(out), HasSubstr("3D/Textures/texture_1.png"));
  EXPECT_FALSE(fs::exists(dir_ / "square.png"));  // inside the package, not beside it
}

}  // namespace
}  // namespace countershade
