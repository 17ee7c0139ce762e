// `countershade preview` run as a process: the PNG it writes, exit codes and messages.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "engine/io/mesh_writer.h"
#include "engine/preview/preview.h"
#include "support/cli_shell.h"
#include "support/preview_test_support.h"
#include "support/textured_fixtures.h"

namespace countershade {
namespace {

namespace fs = std::filesystem;

class PreviewCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("countershade-preview-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    write_ply(dir_ / "sphere.ply", testing::make_icosphere(10.0, 3), {});
  }
  void TearDown() override { fs::remove_all(dir_); }

  /// Runs the CLI through the shell with stdout and stderr captured; returns the exit code.
  int run(const std::string& args) {
    testing::CliOutcome o = testing::run_cli_shell(COUNTERSHADE_CLI, args, dir_);
    out_ = std::move(o.out);
    err_ = std::move(o.err);
    return o.exit_code;
  }

  static std::string read_text(const fs::path& p) { return testing::read_text_file(p); }

  std::optional<Image> read_png(const fs::path& p) {
    const std::string bytes = read_text(p);
    return testing::decode_png(std::as_bytes(std::span(bytes.data(), bytes.size())));
  }

  std::string path(const char* name) const { return (dir_ / name).string(); }

  fs::path dir_;
  std::string out_, err_;
};

TEST_F(PreviewCli, WritesAPngOfTheRequestedSizeAndView) {
  ASSERT_EQ(run("preview " + path("sphere.ply") +
                " --kind enhanced --view top --size 128 --rays 16 --height-mm 20 --quiet -o " +
                path("top.png")),
            0)
      << err_;
  const auto image = read_png(dir_ / "top.png");
  ASSERT_TRUE(image.has_value());
  EXPECT_EQ(image->width(), 128);
  EXPECT_EQ(image->height(), 128);
  EXPECT_FALSE(image->at(64, 55) == kPreviewBackground);
  EXPECT_TRUE(image->at(1, 1) == kPreviewBackground);
  EXPECT_TRUE(out_.empty()) << out_;
}

TEST_F(PreviewCli, ReportsTheRenderAndTheDetailScore) {
  ASSERT_EQ(run("preview " + path("sphere.ply") + " --kind plain --rays 16 --score -o " +
                path("p.png") + " --view=1,1,0 --size=64"),
            0)
      << err_;
  EXPECT_NE(out_.find("plain preview, 64 x 64 px"), std::string::npos) << out_;
  EXPECT_NE(out_.find("fine detail visible:"), std::string::npos) << out_;
}

TEST_F(PreviewCli, UsageErrorsExitTwoAndWriteNothing) {
  const std::string in = path("sphere.ply") + " --rays 16 ";
  EXPECT_EQ(run("preview " + in + "--kind shiny -o " + path("a.png")), 2);
  EXPECT_NE(err_.find("kind"), std::string::npos) << err_;
  EXPECT_EQ(run("preview " + in + "--view under -o " + path("a.png")), 2);
  EXPECT_NE(err_.find("view"), std::string::npos) << err_;
  EXPECT_EQ(run("preview " + in + "--size 20 -o " + path("a.png")), 2);
  EXPECT_NE(err_.find("--size"), std::string::npos) << err_;
  EXPECT_EQ(run("preview " + in + "-o " + path("a.jpg")), 2);
  EXPECT_EQ(run("preview " + in), 2);
  EXPECT_EQ(run("preview " + in + "--strength -1 -o " + path("a.png")), 2);
  EXPECT_FALSE(fs::exists(dir_ / "a.png"));
  EXPECT_FALSE(fs::exists(dir_ / "a.jpg"));
}

TEST_F(PreviewCli, UnreadableInputExitsThree) {
  EXPECT_EQ(run("preview " + path("missing.ply") + " -o " + path("a.png")), 3);
  EXPECT_FALSE(fs::exists(dir_ / "a.png"));
}

TEST_F(PreviewCli, ATexturedScanIsPreviewedFromItsTexture) {
  // The bumpy square's checkerboard of red and blue squares, one per cell: every vertex sits
  // where four squares meet, so colours at the vertices would all be the same purple.
  const fs::path obj = testing::TexturedFixture::bumpy_square(8).write_obj(dir_);
  for (const char* kind : {"plain", "enhanced"}) {
    ASSERT_EQ(run("preview " + obj.string() + " --kind " + kind +
                  " --view top --size 256 --rays 16 --height-mm 20 -o " + path("square.png")),
              0)
        << err_;
    EXPECT_NE(out_.find(std::string(kind) + " preview, 256 x 256 px"), std::string::npos) << out_;
    EXPECT_NE(out_.find("from its texture"), std::string::npos) << out_;
    const auto image = read_png(dir_ / "square.png");
    ASSERT_TRUE(image.has_value());
    std::size_t red = 0, blue = 0, part = 0;
    for (const Rgb8& p : image->pixels()) {
      if (p == kPreviewBackground || p == kPreviewInk) continue;
      ++part;
      red += p.r > p.b + 60 && p.r > p.g + 60;
      blue += p.b > p.r + 60 && p.b > p.g + 60;
    }
    EXPECT_GT(part, 256u * 256u / 4) << kind;
    EXPECT_GT(red, part / 3) << kind;
    EXPECT_GT(blue, part / 3) << kind;
  }
}

TEST_F(PreviewCli, BunnyEndToEnd) {
  const fs::path bunny = fs::path(COUNTERSHADE_SHARED_MESHES) / "stanford-bunny.obj";
  if (!fs::exists(bunny)) GTEST_SKIP() << bunny << " is absent (../shared not mounted)";
  ASSERT_EQ(run("preview " + bunny.string() + " --kind enhanced --rays 32 --quiet -o " +
                path("bunny.png")),
            0)
      << err_;
  const auto image = read_png(dir_ / "bunny.png");
  ASSERT_TRUE(image.has_value());
  EXPECT_EQ(image->width(), 512);
  std::size_t foreground = 0;
  for (const Rgb8& p : image->pixels()) foreground += !(p == kPreviewBackground);
  EXPECT_GT(foreground, 512u * 512u / 10);
}

}  // namespace
}  // namespace countershade
