#include "engine/shading/detail_score.h"

#include <gtest/gtest.h>

#include <stop_token>

#include <nlohmann/json.hpp>

#include "engine/base/errors.h"
#include "engine/numerical/scattering.h"
#include "support/preview_test_support.h"

namespace countershade {
namespace {

using testing::make_bumpy_sphere;
using testing::make_icosphere;

/// A 20 mm sphere with bumps 1.6 mm across (about three scattering radii) and 0.1 mm deep:
/// the fine detail that scattering washes out of a small print. 10242 vertices, 0.35 mm apart.
Params bumpy_params(double strength) {
  Params p;
  p.height_mm = 20.0;
  p.rays = 64;
  p.strength = strength;
  return p;
}

const TriangleMesh& bumpy_sphere() {
  static const TriangleMesh mesh = make_bumpy_sphere(10.0, 5, 0.1, 40.0);
  return mesh;
}

TEST(DetailScore, EnhancedBeatsPlainOnABumpySurface) {
  const Result r = enhance(bumpy_sphere(), bumpy_params(1.0));
  const DetailScore s = detail_score(r);
  EXPECT_GT(s.plain, 0.0);
  EXPECT_LT(s.plain, 1.0);
  EXPECT_GT(s.enhanced, s.plain + 0.1) << s.plain << " -> " << s.enhanced;
  EXPECT_LE(s.enhanced, 1.0);
}

TEST(DetailScore, StrengthZeroGivesExactlyThePlainScore) {
  const Result zero = enhance(bumpy_sphere(), bumpy_params(0.0));
  const DetailScore s0 = detail_score(zero);
  EXPECT_EQ(s0.enhanced, s0.plain);
  // The plain score does not depend on the strength: the same AO, blur and base.
  const Result one = enhance(bumpy_sphere(), bumpy_params(1.0));
  EXPECT_EQ(detail_score(one).plain, s0.plain);
}

TEST(DetailScore, StrengthZeroOnScanColoursGivesThePlainScore) {
  TriangleMesh mesh = bumpy_sphere();
  for (const Vec3f& p : mesh.positions)
    mesh.colors.push_back({0.6f + 0.01f * (p.z / 20.0f), 0.5f, 0.4f});
  Params params = bumpy_params(0.0);
  params.base_color_from_scan = true;
  const DetailScore s = detail_score(enhance(mesh, params));
  EXPECT_EQ(s.enhanced, s.plain);
  params.strength = 1.0;
  const DetailScore s1 = detail_score(enhance(mesh, params));
  EXPECT_EQ(s1.plain, s.plain);
  EXPECT_GT(s1.enhanced, s1.plain + 0.1);
}

TEST(DetailScore, LaplacianModeAlsoRecoversDetail) {
  Params params = bumpy_params(1.0);
  params.scattering.model = ScatteringOptions::Model::laplacian;
  params.scattering.iterations = 10;
  const DetailScore s = detail_score(enhance(bumpy_sphere(), params));
  EXPECT_GT(s.enhanced, s.plain + 0.1) << s.plain << " -> " << s.enhanced;
}

TEST(DetailScore, ColoursThatUndoTheBlurExactlyScoreOne) {
  // With albedo = ao / blurred, the enhanced print E = albedo x blurred is the opaque
  // shading itself, so its detail correlates perfectly.
  const Result r = enhance(bumpy_sphere(), bumpy_params(1.0));
  std::vector<Color3f> colors(r.ao.size());
  for (std::size_t v = 0; v < colors.size(); ++v) {
    const float g = r.ao[v] / r.blurred[v];
    colors[v] = {g, g, g};
  }
  const HeatDiffusion heat(r.mesh_mm);
  const DetailScore s =
      detail_score(r.mesh_mm, r.ao, r.blurred, colors, r.params.scattering, {}, &heat);
  EXPECT_NEAR(s.enhanced, 1.0, 1e-3);
  EXPECT_EQ(s.plain, detail_score(r).plain);
  EXPECT_LT(s.plain, 0.9);
  // A prebuilt solver and a fresh one give the same scores.
  const DetailScore fresh = detail_score(r.mesh_mm, r.ao, r.blurred, colors, r.params.scattering);
  EXPECT_NEAR(fresh.plain, s.plain, 1e-9);
  EXPECT_NEAR(fresh.enhanced, s.enhanced, 1e-9);
}

TEST(DetailScore, BalancedAmplitudeAtStrengthOneRecoversTheOpaqueDetail) {
  // Balanced colours c (1 + d / blurred) print as c x ao wherever they do not clamp: the
  // enhanced print is the opaque shading, its score 1 up to the clamped vertices.
  Params params = bumpy_params(1.0);
  params.amplitude = ShadingAmplitude::balanced;
  const Result r = enhance(bumpy_sphere(), params);
  const DetailScore s = detail_score(r);
  EXPECT_EQ(to_json(r.report)["shading"]["amplitude"], "balanced");
  const auto clamped = to_json(r.report)["shading"]["clamped_vertices"].get<std::size_t>();
  EXPECT_LT(clamped, r.ao.size() / 100) << "clamping should be rare on gentle bumps";
  EXPECT_GT(s.enhanced, 0.99) << s.plain << " -> " << s.enhanced << ", " << clamped << " clamped";
  EXPECT_EQ(s.plain, detail_score(enhance(bumpy_sphere(), bumpy_params(1.0))).plain);
  params.strength = 0.0;
  const DetailScore s0 = detail_score(enhance(bumpy_sphere(), params));
  EXPECT_EQ(s0.enhanced, s0.plain);
  EXPECT_EQ(s0.plain, s.plain);
}

TEST(DetailScore, NoDetailScoresZero) {
  TriangleMesh mesh = make_icosphere(10.0, 3);
  testing::place_at_origin(mesh);
  const std::size_t n = mesh.vertex_count();
  const std::vector<float> ones(n, 1.0f);
  const std::vector<Color3f> grey(n, Color3f{0.5f, 0.5f, 0.5f});
  const DetailScore s = detail_score(mesh, ones, ones, grey, ScatteringOptions{});
  EXPECT_EQ(s.plain, 0.0);
  EXPECT_EQ(s.enhanced, 0.0);
}

TEST(DetailScore, MismatchedFieldsAndCancellationThrow) {
  TriangleMesh mesh = make_icosphere(10.0, 2);
  const std::size_t n = mesh.vertex_count();
  const std::vector<float> ones(n, 1.0f);
  const std::vector<Color3f> grey(n, Color3f{0.5f, 0.5f, 0.5f});
  EXPECT_THROW(detail_score(mesh, std::vector<float>(n - 1), ones, grey, {}), Error);
  EXPECT_THROW(detail_score(mesh, ones, ones, std::vector<Color3f>(2), {}), Error);
  std::stop_source stop;
  stop.request_stop();
  RunControl control;
  control.stop = stop.get_token();
  std::vector<float> ao = ones;
  ao[0] = 0.5f;
  EXPECT_THROW(detail_score(mesh, ao, ones, grey, {}, control), Canceled);
}

}  // namespace
}  // namespace countershade
