// The pipeline front door on generated meshes with known answers.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <numeric>
#include <stop_token>

#include <nlohmann/json.hpp>

#include "engine/base/errors.h"
#include "engine/io/mesh_reader.h"
#include "engine/pipeline/enhance.h"
#include "support/test_meshes.h"

namespace countershade {
namespace {

Params quick_params() {
  Params p;
  p.rays = 32;
  return p;
}

double standard_deviation(std::span<const Color3f> colors) {
  double sum = 0, sum2 = 0;
  for (const auto& c : colors) sum += c.r, sum2 += double(c.r) * c.r;
  const double n = static_cast<double>(colors.size());
  return std::sqrt(std::max(0.0, sum2 / n - (sum / n) * (sum / n)));
}

TEST(Enhance, OpenPlaneIsUniformMidGrey) {
  // A plane sees the whole sky everywhere, so there is nothing to counter-shade.
  Params p = quick_params();
  p.fit = true;
  const Result r = enhance(testing::make_plane(10.0, 20), p);
  ASSERT_EQ(r.colors.size(), r.mesh_mm.vertex_count());
  for (std::size_t i = 0; i < r.colors.size(); ++i) {
    ASSERT_NEAR(r.ao[i], 1.0f, 1e-6f) << "vertex " << i;
    ASSERT_NEAR(r.colors[i].r, 0.5f, 1e-4f) << "vertex " << i;
    ASSERT_EQ(r.colors[i].r, r.colors[i].g);
    ASSERT_EQ(r.colors[i].g, r.colors[i].b);
  }
}

TEST(Enhance, DefaultSizeIs100MmTallWithEstimates) {
  const Result r = enhance(testing::make_bumpy_sphere(1.0, 3, 0.05, 12.0), quick_params());
  EXPECT_NEAR(r.placement.box_mm.size().z, 100.0, 1e-3);
  EXPECT_NEAR(r.placement.box_mm.min.z, 0.0, 1e-6);
  EXPECT_EQ(r.estimate.layers, 981);  // ceil(100 / 0.102)
  const nlohmann::json report = to_json(r.report);
  const auto& e = report.at("estimate");
  EXPECT_EQ(e.at("layers"), 981);
  EXPECT_NEAR(e.at("size_mm").at("z").get<double>(), 100.0, 1e-3);
  EXPECT_GT(e.at("volume_cm3").get<double>(), 0.0);
  for (const char* key :
       {"engine", "input", "mesh", "params", "estimate", "ambient_occlusion", "shading", "seconds"})
    EXPECT_TRUE(report.contains(key)) << key;
  EXPECT_TRUE(report["seconds"].contains("ambient_occlusion"));
  EXPECT_EQ(report["params"]["rays"], 32);
}

TEST(Enhance, BumpsGetContrastThatGrowsWithStrength) {
  const TriangleMesh bumpy = testing::make_bumpy_sphere(1.0, 4, 0.04, 14.0);
  // The paper's mapping, whose colour contrast does not depend on the print size.
  Params subtle = quick_params();
  subtle.amplitude = ShadingAmplitude::percentile;
  subtle.strength = 0.25;
  Params strong = subtle;
  strong.strength = 1.0;
  const Result a = enhance(bumpy, subtle);
  const Result b = enhance(bumpy, strong);
  const double sa = standard_deviation(a.colors), sb = standard_deviation(b.colors);
  EXPECT_GT(sa, 0.005);
  // Below clipping, contrast is linear in strength.
  EXPECT_NEAR(sb / sa, 4.0, 0.6);
  double mean = 0;
  for (const auto& c : b.colors) mean += c.r;
  EXPECT_NEAR(mean / static_cast<double>(b.colors.size()), 0.5, 0.05);
}

TEST(Enhance, DeterministicAcrossThreadCounts) {
  const TriangleMesh bumpy = testing::make_bumpy_sphere(1.0, 3, 0.05, 10.0);
  RunControl one, two;
  one.threads = 1;
  two.threads = 2;
  const Result a = enhance(bumpy, quick_params(), one);
  const Result b = enhance(bumpy, quick_params(), two);
  ASSERT_EQ(a.ao.size(), b.ao.size());
  EXPECT_EQ(a.ao, b.ao);
}

TEST(Enhance, StopRequestedBeforeStartCancels) {
  std::stop_source stop;
  stop.request_stop();
  RunControl control;
  control.stop = stop.get_token();
  EXPECT_THROW(enhance(testing::make_icosphere(1.0, 3), quick_params(), control), Canceled);
}

TEST(Enhance, CancelDuringOcclusionStopsPromptly) {
  std::stop_source stop;
  RunControl control;
  control.stop = stop.get_token();
  std::atomic<bool> saw_scattering{false};
  control.on_progress = [&](Stage stage, double fraction) {
    if (stage == Stage::ambient_occlusion && fraction > 0.05) stop.request_stop();
    if (stage == Stage::scattering) saw_scattering = true;
  };
  Params p;
  p.rays = 1024;
  EXPECT_THROW(enhance(testing::make_bumpy_sphere(1.0, 5, 0.05, 10.0), p, control), Canceled);
  EXPECT_FALSE(saw_scattering.load());
}

TEST(Enhance, ProgressVisitsStagesInOrderAndFinishes) {
  std::vector<std::pair<Stage, double>> seen;
  RunControl control;
  control.on_progress = [&](Stage s, double f) { seen.emplace_back(s, f); };
  enhance(testing::make_icosphere(1.0, 3), quick_params(), control);
  ASSERT_FALSE(seen.empty());
  for (std::size_t i = 1; i < seen.size(); ++i) {
    EXPECT_LE(static_cast<int>(seen[i - 1].first), static_cast<int>(seen[i].first));
    if (seen[i - 1].first == seen[i].first) {
      EXPECT_LE(seen[i - 1].second, seen[i].second);
    }
  }
  bool ao_done = false;
  for (const auto& [s, f] : seen) ao_done |= (s == Stage::ambient_occlusion && f == 1.0);
  EXPECT_TRUE(ao_done);
}

TEST(Enhance, ScanColoursNeedAColouredScan) {
  Params p = quick_params();
  p.base_color_from_scan = true;
  EXPECT_THROW(enhance(testing::make_icosphere(1.0, 2), p), ParamError);
  TriangleMesh coloured = testing::make_icosphere(1.0, 2);
  coloured.colors.assign(coloured.vertex_count(), Color3f{0.8f, 0.2f, 0.2f});
  const Result r = enhance(coloured, p);
  // A sphere is evenly lit, so the colours stay the scan's.
  for (const auto& c : r.colors) {
    ASSERT_NEAR(c.r, 0.8f, 0.02f);
    ASSERT_NEAR(c.g, 0.2f, 0.01f);
  }
}

TEST(Enhance, TooTallFailsNamingZ) {
  Params p = quick_params();
  p.height_mm = 250;
  // A spindle five times taller than wide: at 250 mm only Z exceeds the volume.
  TriangleMesh spindle = testing::make_icosphere(1.0, 2);
  for (auto& v : spindle.positions) v.z *= 5.0f;
  try {
    enhance(spindle, p);
    FAIL() << "accepted a 250 mm part";
  } catch (const DoesNotFitError& e) {
    EXPECT_EQ(e.axis(), 'Z');
    EXPECT_NEAR(e.excess_mm(), 46.0, 1e-6);
  }
}

TEST(Enhance, WriteResultRefusesUnknownExtension) {
  const Result r = enhance(testing::make_icosphere(1.0, 1), quick_params());
  const auto path = std::filesystem::temp_directory_path() / "countershade-out.stl";
  EXPECT_THROW(write_result(path, r), ParamError);
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(Enhance, ResultKeepsInputVertexOrder) {
  TriangleMesh mesh = testing::make_icosphere(1.0, 2);
  // An unreferenced vertex in the middle is dropped; every other vertex keeps its place.
  mesh.positions.insert(mesh.positions.begin() + 5, Vec3f{9, 9, 9});
  for (auto& t : mesh.triangles)
    for (auto& v : t)
      if (v >= 5) ++v;
  const Result r = enhance(mesh, quick_params());
  ASSERT_EQ(r.mesh_mm.vertex_count(), mesh.vertex_count() - 1);
  for (std::size_t i = 0; i < r.source_vertex.size(); ++i)
    EXPECT_EQ(r.source_vertex[i], i < 5 ? i : i + 1);
}

}  // namespace
}  // namespace countershade

namespace countershade {
namespace {

TEST(Enhance, ReportsThePredictedDetailErrors) {
  // The report carries the detail score of the fast print model: the default's colours must
  // bring the predicted print closer to the opaque detail than the plain print, the scores
  // are 1 - error (at least 0), and at strength 0 both are the same number.
  const TriangleMesh bumpy = testing::make_bumpy_sphere(1.0, 5, 0.03, 30.0);
  Params p;
  p.rays = 64;
  p.height_mm = 20;
  p.scattering.radius_mm = 0.3;
  const nlohmann::json score = to_json(enhance(bumpy, p).report).at("detail_score");
  const double plain = score.at("plain_error").get<double>();
  const double enhanced = score.at("enhanced_error").get<double>();
  EXPECT_LT(enhanced, 0.7 * plain) << score;
  EXPECT_DOUBLE_EQ(score.at("enhanced").get<double>(), std::max(0.0, 1.0 - enhanced));
  EXPECT_DOUBLE_EQ(score.at("plain").get<double>(), std::max(0.0, 1.0 - plain));
  EXPECT_EQ(score.at("band_mm").get<double>(), 1.0);
  p.strength = 0;
  const Result flat = enhance(bumpy, p);
  EXPECT_DOUBLE_EQ(to_json(flat.report)["detail_score"]["plain_error"].get<double>(),
                   to_json(flat.report)["detail_score"]["enhanced_error"].get<double>());
}

TEST(Enhance, ThinLightOnlyWhenAskedAndOnlyOnThinParts) {
  // A sphere 20 mm across, walk radius 0.4 mm: every far side is beyond 8 R, so the thin light
  // is 0 everywhere and the colours are those without it. The same sphere 1 mm across, as thick
  // as the walk radius of 1 mm: light goes through, and the colours change.
  const TriangleMesh sphere = testing::make_icosphere(1.0, 3);
  Params p = quick_params();
  p.height_mm = 20;
  p.scattering.radius_mm = 0.1;
  const Result off = enhance(sphere, p);
  EXPECT_TRUE(off.thin.empty());
  p.scattering.thin_light = true;
  const Result thick = enhance(sphere, p);
  ASSERT_EQ(thick.thin.size(), sphere.vertex_count());
  for (const float t : thick.thin) EXPECT_EQ(t, 0.0f);
  EXPECT_EQ(thick.colors, off.colors);
  p.height_mm = 1;
  p.scattering.radius_mm = 0.246;
  const Result thin = enhance(sphere, p);
  p.scattering.thin_light = false;
  const Result plain = enhance(sphere, p);
  ASSERT_EQ(thin.thin.size(), sphere.vertex_count());
  // (A ray through the centre may slip through the antipodal vertex: nearly all, not all.)
  const auto lit = std::count_if(thin.thin.begin(), thin.thin.end(),
                                 [](float t) { return std::abs(t) > 0.01f; });
  EXPECT_GT(static_cast<double>(lit), 0.98 * static_cast<double>(sphere.vertex_count()));
  EXPECT_NE(thin.colors, plain.colors);
}

TEST(Enhance, GlowGainScalesTheGlowTheColoursCorrect) {
  // The glow the print is predicted to show is the slabs' fit times the gain: 1.2 under the
  // uniform sky unless asked, so a uniform run equals one given 1.2 and its glow is 1.2 times
  // that of gain 1 at every vertex; gain 0 leaves the blur alone.
  const TriangleMesh bumpy = testing::make_bumpy_sphere(1.0, 3, 0.05, 10.0);
  Params p = quick_params();
  p.height_mm = 20;
  p.lighting.model = Lighting::Model::uniform;
  const Result sky = enhance(bumpy, p);
  p.glow_gain = 1.2;
  const Result given = enhance(bumpy, p);
  EXPECT_EQ(sky.glow, given.glow);
  EXPECT_EQ(sky.colors, given.colors);
  p.glow_gain = 1.0;
  const Result fit = enhance(bumpy, p);
  ASSERT_EQ(fit.glow.size(), bumpy.vertex_count());
  double largest = 0;
  for (std::size_t i = 0; i < fit.glow.size(); ++i) {
    largest = std::max(largest, double(std::abs(fit.glow[i])));
    // Within the model's clamp to [-0.5, 1], which these shallow bumps never reach.
    ASSERT_NEAR(sky.glow[i], 1.2f * fit.glow[i], 1e-5f) << "vertex " << i;
  }
  EXPECT_GT(largest, 0.01);  // the bumps do glow, so the comparison above means something
  EXPECT_NE(sky.colors, fit.colors);
  p.glow_gain = 0.0;
  const Result none = enhance(bumpy, p);
  for (const float g : none.glow) ASSERT_EQ(g, 0.0f);
  EXPECT_DOUBLE_EQ(to_json(sky.report)["params"]["glow_gain"].get<double>(), 1.2);
}

}  // namespace
}  // namespace countershade
