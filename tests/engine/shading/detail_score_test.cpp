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
  // Bumps about one walk radius across: the plain print's glow and blur put it further from
  // the opaque detail than the detail itself (error above 1, score 0); the default's colours
  // bring it most of the way back.
  const Result r = enhance(bumpy_sphere(), bumpy_params(1.0));
  const DetailScore s = detail_score(r);
  EXPECT_GT(s.plain_error, 0.5);
  EXPECT_LT(s.enhanced_error, 0.5 * s.plain_error) << s.plain_error << " -> " << s.enhanced_error;
  EXPECT_GT(s.enhanced, s.plain);
  EXPECT_LE(s.enhanced, 1.0);
  EXPECT_EQ(s.band_mm, 1.0);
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
  EXPECT_EQ(s1.plain_error, s.plain_error);
  EXPECT_LT(s1.enhanced_error, 0.5 * s1.plain_error);
}

TEST(DetailScore, LaplacianModeAlsoRecoversDetail) {
  Params params = bumpy_params(1.0);
  params.scattering.model = ScatteringOptions::Model::laplacian;
  params.scattering.iterations = 10;
  const DetailScore s = detail_score(enhance(bumpy_sphere(), params));
  EXPECT_GT(s.enhanced, s.plain + 0.1) << s.plain << " -> " << s.enhanced;
}

DetailScoreInputs inputs_of(const std::vector<float>& ao, const std::vector<float>& shading,
                            const std::vector<Color3f>& colors, float base_albedo) {
  DetailScoreInputs in;
  in.ao = ao;
  in.shading = shading;
  in.colors = colors;
  in.base_albedo = base_albedo;
  return in;
}

TEST(DetailScore, ColoursThatUndoThePrintExactlyScoreOne) {
  // With albedo = 0.5 ao / shading, the enhanced print albedo x shading is the opaque
  // shading 0.5 ao itself: error 0, score 1. The plain print's error is the high-pass of
  // 0.5 (shading - ao) against that of 0.5 ao.
  const Result r = enhance(bumpy_sphere(), bumpy_params(1.0));
  std::vector<float> shading = r.blurred;
  for (std::size_t v = 0; v < shading.size(); ++v) shading[v] *= 1.0f + r.glow[v];
  std::vector<Color3f> colors(r.ao.size());
  for (std::size_t v = 0; v < colors.size(); ++v) {
    const float g = 0.5f * r.ao[v] / shading[v];
    colors[v] = {g, g, g};
  }
  const HeatDiffusion heat(r.mesh_mm);
  const DetailScore s = detail_score(r.mesh_mm, inputs_of(r.ao, shading, colors, 0.5f), {}, &heat);
  EXPECT_NEAR(s.enhanced_error, 0.0, 1e-3);
  EXPECT_NEAR(s.enhanced, 1.0, 1e-3);
  EXPECT_NEAR(s.plain, detail_score(r).plain, 1e-9);
  EXPECT_GT(s.plain_error, 0.1);
  EXPECT_NEAR(s.plain, std::max(0.0, 1.0 - s.plain_error), 1e-12);
  // A prebuilt solver and a fresh one give the same scores.
  const DetailScore fresh = detail_score(r.mesh_mm, inputs_of(r.ao, shading, colors, 0.5f));
  EXPECT_NEAR(fresh.plain_error, s.plain_error, 1e-9);
  EXPECT_NEAR(fresh.enhanced_error, s.enhanced_error, 1e-9);
}

TEST(DetailScore, ErrorIsTheHighPassDistanceOnAHandCheckedField) {
  // ao = 1 + a phi, shading = 1 + b phi for one eigenmode phi of the sphere's Laplacian (a
  // coordinate, eigenvalue 2 / rho^2): the high-pass is linear and scales phi alike in both,
  // so error = |b - a| / |a| whatever the band, and a plain print whose detail has faded to
  // a quarter (b = a / 4) has error 0.75.
  TriangleMesh mesh = make_icosphere(10.0, 4);
  testing::place_at_origin(mesh);
  const std::size_t n = mesh.vertex_count();
  std::vector<float> ao(n), shading(n);
  for (std::size_t v = 0; v < n; ++v) {
    const float phi = mesh.positions[v].z / 10.0f;
    ao[v] = 0.8f + 0.1f * phi;
    shading[v] = 0.8f + 0.025f * phi;
  }
  const std::vector<Color3f> grey(n, Color3f{0.5f, 0.5f, 0.5f});
  const DetailScore s = detail_score(mesh, inputs_of(ao, shading, grey, 0.5f));
  EXPECT_NEAR(s.plain_error, 0.75, 0.01);
  EXPECT_EQ(s.enhanced_error, s.plain_error);
  EXPECT_NEAR(s.plain, 0.25, 0.01);
}

TEST(DetailScore, ATextureOutputIsScoredWithTheColoursItsGainPrints) {
  // Four points of equal area, the band's blur their mean: the high-pass of f is f - mean(f).
  // ao = 0.8 +- 0.1 against a print showing a flat 0.8: the plain print's detail is gone,
  // error 1. A gain of ao / shading per point prints clamp(base x gain): the print is the
  // opaque shading itself, error 0; a gain of 1 prints the plain colours; a gain that clamps
  // the colour at 1 everywhere prints a flat colour again.
  const std::vector<double> area(4, 0.25);
  const std::vector<float> ao{0.7f, 0.9f, 0.7f, 0.9f}, shading(4, 0.8f);
  const std::vector<Color3f> base(4, Color3f{0.5f, 0.5f, 0.5f});
  const DetailLowPass mean = [](std::span<const std::span<const float>> fields) {
    std::vector<std::vector<float>> out;
    for (const auto& f : fields) {
      float sum = 0;
      for (const float v : f) sum += v;
      out.emplace_back(f.size(), sum / static_cast<float>(f.size()));
    }
    return out;
  };
  std::vector<float> undo(4);
  for (std::size_t v = 0; v < 4; ++v) undo[v] = ao[v] / shading[v];
  const DetailScore exact = texture_detail_score(area, ao, shading, base, undo, mean);
  EXPECT_NEAR(exact.plain_error, 1.0, 1e-6);
  EXPECT_NEAR(exact.enhanced_error, 0.0, 1e-6);
  EXPECT_NEAR(exact.enhanced, 1.0, 1e-6);
  const DetailScore unit =
      texture_detail_score(area, ao, shading, base, std::vector<float>(4, 1.0f), mean);
  EXPECT_EQ(unit.enhanced_error, unit.plain_error);
  const DetailScore clamped =
      texture_detail_score(area, ao, shading, base, std::vector<float>(4, 10.0f), mean);
  EXPECT_NEAR(clamped.enhanced_error, 1.0, 1e-6);
  EXPECT_THROW(texture_detail_score(area, ao, shading, base, std::vector<float>(3, 1.0f), mean),
               Error);
}

TEST(DetailScore, OptimisedComesClosestToTheOpaqueDetail) {
  // The default amplitude fits the predicted print to the opaque shading: it must beat the
  // paper's mappings on the score's own model, and the percentile mapping over-corrects.
  const DetailScore optimised = detail_score(enhance(bumpy_sphere(), bumpy_params(1.0)));
  Params params = bumpy_params(1.0);
  params.amplitude = ShadingAmplitude::balanced;
  const DetailScore balanced = detail_score(enhance(bumpy_sphere(), params));
  params.amplitude = ShadingAmplitude::percentile;
  const DetailScore percentile = detail_score(enhance(bumpy_sphere(), params));
  EXPECT_LT(optimised.enhanced_error, balanced.enhanced_error);
  EXPECT_LT(optimised.enhanced_error, percentile.enhanced_error);
  EXPECT_LT(optimised.enhanced_error, 0.5 * optimised.plain_error);
  EXPECT_EQ(optimised.plain, balanced.plain);  // the plain print does not depend on the mode
  params.strength = 0.0;
  const DetailScore s0 = detail_score(enhance(bumpy_sphere(), params));
  EXPECT_EQ(s0.enhanced, s0.plain);
  EXPECT_EQ(s0.plain, optimised.plain);
}

TEST(DetailScore, NoDetailScoresZero) {
  TriangleMesh mesh = make_icosphere(10.0, 3);
  testing::place_at_origin(mesh);
  const std::size_t n = mesh.vertex_count();
  const std::vector<float> ones(n, 1.0f);
  const std::vector<Color3f> grey(n, Color3f{0.5f, 0.5f, 0.5f});
  const DetailScore s = detail_score(mesh, inputs_of(ones, ones, grey, 0.5f));
  EXPECT_EQ(s.plain, 0.0);
  EXPECT_EQ(s.enhanced, 0.0);
  EXPECT_EQ(s.plain_error, 0.0);
}

TEST(DetailScore, MismatchedFieldsAndCancellationThrow) {
  TriangleMesh mesh = make_icosphere(10.0, 2);
  const std::size_t n = mesh.vertex_count();
  const std::vector<float> ones(n, 1.0f), short_field(n - 1, 1.0f);
  const std::vector<Color3f> grey(n, Color3f{0.5f, 0.5f, 0.5f}), two(2);
  EXPECT_THROW(detail_score(mesh, inputs_of(short_field, ones, grey, 0.5f)), Error);
  EXPECT_THROW(detail_score(mesh, inputs_of(ones, ones, two, 0.5f)), Error);
  std::stop_source stop;
  stop.request_stop();
  RunControl control;
  control.stop = stop.get_token();
  std::vector<float> ao = ones;
  ao[0] = 0.5f;
  EXPECT_THROW(detail_score(mesh, inputs_of(ao, ones, grey, 0.5f), control), Canceled);
}

}  // namespace
}  // namespace countershade
