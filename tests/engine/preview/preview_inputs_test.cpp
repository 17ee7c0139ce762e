#include "engine/preview/preview_inputs.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include <unistd.h>

#include "engine/base/errors.h"
#include "support/preview_test_support.h"

namespace countershade {
namespace {

using testing::make_bumpy_sphere;

class PreviewInputsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("countershade_preview_inputs_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  static Result bumpy_result(bool scan_colours) {
    TriangleMesh mesh = make_bumpy_sphere(10.0, 3, 0.1, 40.0);
    Params params;
    params.height_mm = 20;
    params.rays = 16;
    if (scan_colours) {
      for (const Vec3f& p : mesh.positions)
        mesh.colors.push_back({0.6f + 0.01f * std::sin(p.x), 0.5f, 0.3f + 0.01f * p.z});
      params.base_color_from_scan = true;
    }
    return enhance(mesh, params);
  }

  std::filesystem::path dir_;
};

TEST_F(PreviewInputsTest, RoundTripKeepsEveryFieldAColourQuantisedToEightBits) {
  const Result r = bumpy_result(false);
  const auto path = dir_ / "inputs.ply";
  write_preview_inputs(path, r);
  const PreviewInputs in = read_preview_inputs(path);
  ASSERT_EQ(in.mesh_mm.vertex_count(), r.mesh_mm.vertex_count());
  EXPECT_EQ(in.mesh_mm.positions, r.mesh_mm.positions);
  EXPECT_EQ(in.mesh_mm.triangles, r.mesh_mm.triangles);
  EXPECT_EQ(in.ao, r.ao);
  EXPECT_EQ(in.blurred, r.blurred);
  ASSERT_FALSE(r.glow.empty());  // the heat model's job has a glow, and its previews show it
  EXPECT_EQ(in.glow, r.glow);
  for (std::size_t v = 0; v < r.colors.size(); ++v) {
    EXPECT_NEAR(in.colors[v].r, r.colors[v].r, 0.5 / 255 + 1e-6) << v;
    EXPECT_NEAR(in.colors[v].b, r.colors[v].b, 0.5 / 255 + 1e-6) << v;
    EXPECT_EQ(in.base_colors[v], r.params.base_color) << v;
  }
  // Plain and opaque use no counter-shaded colour: exactly the result's appearance, and the
  // same picture.
  for (const PreviewKind kind : {PreviewKind::plain, PreviewKind::opaque})
    EXPECT_EQ(preview_appearance(in, kind), preview_appearance(r, kind));
  const PreviewRenderer from_file(in.mesh_mm), from_memory(r.mesh_mm);
  EXPECT_TRUE(
      from_file.render(preview_appearance(in, PreviewKind::plain), PreviewView::top(), 96) ==
      from_memory.render(preview_appearance(r, PreviewKind::plain), PreviewView::top(), 96));
}

TEST_F(PreviewInputsTest, ScanColoursAreTheBaseOfPlainAndOpaque) {
  const Result r = bumpy_result(true);
  const auto path = dir_ / "scan.ply";
  write_preview_inputs(path, r);
  const PreviewInputs in = read_preview_inputs(path);
  EXPECT_EQ(in.base_colors, r.mesh_mm.colors);
  EXPECT_EQ(preview_appearance(in, PreviewKind::opaque),
            preview_appearance(r, PreviewKind::opaque));
}

TEST_F(PreviewInputsTest, InputsWrittenBeforeTheGlowStillReadAndRenderWithout) {
  Result r = bumpy_result(false);
  r.glow.clear();  // as a job finished before the glow existed wrote them
  const auto path = dir_ / "old.ply";
  write_preview_inputs(path, r);
  const PreviewInputs in = read_preview_inputs(path);
  EXPECT_TRUE(in.glow.empty());
  const auto plain = preview_appearance(in, PreviewKind::plain);
  for (std::size_t v = 0; v < plain.size(); v += 17)
    EXPECT_FLOAT_EQ(plain[v].r, r.params.base_color.r * r.blurred[v]) << v;
}

TEST_F(PreviewInputsTest, APlainResultFileIsRefusedNamingTheMissingProperty) {
  const Result r = bumpy_result(false);
  const auto path = dir_ / "result.ply";
  write_result(path, r);
  try {
    read_preview_inputs(path);
    FAIL() << "accepted a result file without fields";
  } catch (const MeshFormatError& e) {
    EXPECT_NE(std::string(e.what()).find("'ao'"), std::string::npos) << e.what();
    EXPECT_EQ(e.where().file, path.string());
  }
  EXPECT_THROW(read_preview_inputs(dir_ / "missing.ply"), Error);
}

}  // namespace
}  // namespace countershade
