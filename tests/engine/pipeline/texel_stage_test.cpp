// Shading at the texel size: occlusion traced between a coarse mesh's vertices resolves a
// groove that the vertices miss (against the analytic answer for a long slot), texels on both
// sides of a UV seam that are the same surface point agree within one 8-bit step, strength 0
// leaves a checkerboard unchanged texel for texel, and the report gives the texel size used.
// The stage gives the same texture on one thread as on several, reports its progress rising
// to 1 and stops inside its occlusion when cancelled, and its blur keeps its width in mm on a
// mesh far coarser than the radius (a step on a two-triangle plate against the erf profile).
#include "engine/pipeline/texel_stage.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stop_token>

#include "engine/base/errors.h"
#include "engine/geometry/vertex_normals.h"
#include "engine/numerical/scattering.h"
#include "engine/pipeline/enhance.h"
#include "support/textured_fixtures.h"

namespace countershade {
namespace {

/// A plate 20 mm long (x) and 10 mm wide (y) with a slot 1 mm wide and 1 mm deep along x,
/// meshed with vertices at x = 0 and x = 20 only: 20 mm between vertices along the slot.
TexturedMesh slotted_plate() {
  TexturedMesh m;
  const float section[][2] = {{-5, 0}, {-0.5f, 0}, {-0.5f, -1}, {0.5f, -1}, {0.5f, 0}, {5, 0}};
  for (const float x : {0.0f, 20.0f})
    for (const auto& s : section) m.mesh.positions.emplace_back(x, s[0], s[1]);
  for (std::uint32_t k = 0; k + 1 < 6; ++k) {
    const std::uint32_t a = k, b = k + 1, c = k + 7, d = k + 6;
    for (const Triangle& t : {Triangle{a, c, b}, Triangle{a, d, c}}) {
      m.mesh.triangles.push_back(t);
      std::array<TexCoord, 3> uv{};
      for (std::size_t i = 0; i < 3; ++i)
        uv[i] = {m.mesh.positions[t[i]].x / 20.0f, (m.mesh.positions[t[i]].y + 5.0f) / 10.0f};
      m.corner_uv.push_back(uv);
      m.face_material.push_back(0);
    }
  }
  m.materials.push_back({"grey", {1, 1, 1}, std::nullopt});
  return m;
}

/// Accessibility under a uniform sky at the middle of a long slot's floor: the visible sky is
/// the wedge between the planes through the floor point and the slot's two rims. Projected onto
/// the unit disk (Nusselt's analogue: the cosine-weighted share is the projected area over pi)
/// such a plane at angle a from the normal is a half-ellipse of semi-axes 1 and sin a, so the
/// share is sin a = (w / 2) / sqrt((w / 2)^2 + d^2).
double slot_floor_centre_ao(double width, double depth) {
  const double half = width / 2.0;
  return half / std::sqrt(half * half + depth * depth);
}

TEST(TexelStage, OcclusionAtTheTexelsResolvesASlotBetweenTheVertices) {
  const TexturedMesh plate = slotted_plate();
  const std::vector<Vec3f> normals = vertex_normals(plate.mesh, NormalWeighting::angle);
  const RayScene scene(shared_ray_device(), plate.mesh.positions, plate.mesh.triangles);
  AoOptions ao;
  ao.rays = 256;
  const std::vector<float> vertex_ao = ambient_occlusion(scene, plate.mesh.positions, normals, ao);
  TexelShadingInputs in;
  in.mesh_mm = &plate;
  in.normals = normals;
  in.scene = &scene;
  in.ao = ao;
  in.vertex_ao = vertex_ao;
  in.blur = [](std::span<const float> f) { return std::vector<float>(f.begin(), f.end()); };
  in.texel_mm = 0.25;
  std::size_t traced_everywhere = 0;
  for (const bool adaptive : {false, true}) {
    SCOPED_TRACE(adaptive ? "traced where not linear" : "traced everywhere");
    in.adaptive = adaptive;
    const TexelShading t = texel_shading(in);
    EXPECT_LE(t.refined.longest_edge, 0.25);
    EXPECT_EQ(t.rays, t.traced_points * 256u);
    const std::size_t new_points = t.refined.mesh.vertex_count() - plate.mesh.vertex_count();
    if (!adaptive) {
      EXPECT_EQ(t.traced_points, new_points) << "the input vertices keep the vertex path's";
      traced_everywhere = t.traced_points;
    } else {
      EXPECT_LT(t.traced_points, traced_everywhere / 3) << "the flat plate is interpolated";
    }

    // The floor's centre line in the middle half of the slot, away from its open ends.
    double texel_sum = 0, vertex_sum = 0;
    int count = 0;
    for (std::size_t v = 0; v < t.refined.mesh.vertex_count(); ++v) {
      const Vec3f& p = t.refined.mesh.positions[v];
      if (std::abs(p.y) > 0.07f || p.z > -0.99f || p.x < 5.0f || p.x > 15.0f) continue;
      texel_sum += t.ao[v];
      vertex_sum += interpolate(std::span(&t.refined.blend[v], 1), vertex_ao)[0];
      ++count;
    }
    ASSERT_GT(count, 20);
    const double expected = slot_floor_centre_ao(1.0, 1.0);  // 0.447
    EXPECT_NEAR(texel_sum / count, expected, 0.03) << "the slot's floor at the texels";
    EXPECT_GT(vertex_sum / count, expected + 0.1) << "the vertices at the slot's open ends";
  }
}

/// A square in two UV charts cut along x = 0.5, each chart 30 texels per unit of length, placed
/// so that the cut runs through texel centres in both (column 15 of chart 0, column 40 of chart
/// 1), in one grey 64 x 32 image; a ridge along x crosses the cut, so the shading varies along
/// it.
TexturedMesh seamed_square() {
  TexturedMesh m;
  constexpr int kCells = 6;
  for (int j = 0; j <= kCells; ++j)
    for (int i = 0; i <= kCells; ++i) {
      const float x = static_cast<float>(i) / kCells, y = static_cast<float>(j) / kCells;
      m.mesh.positions.emplace_back(x, y, 0.3f * std::exp(-40.0f * (y - 0.5f) * (y - 0.5f)));
    }
  for (int j = 0; j < kCells; ++j)
    for (int i = 0; i < kCells; ++i) {
      const auto v00 = static_cast<std::uint32_t>(j * (kCells + 1) + i);
      const std::uint32_t v10 = v00 + 1, v01 = v00 + kCells + 1, v11 = v01 + 1;
      const int chart_column = 2 * i < kCells ? 0 : 40 - 5 * kCells / 2;
      for (const Triangle& t : {Triangle{v00, v10, v11}, Triangle{v00, v11, v01}}) {
        std::array<TexCoord, 3> uv{};
        for (std::size_t k = 0; k < 3; ++k) {
          const int ci = static_cast<int>(t[k]) % (kCells + 1),
                    cj = static_cast<int>(t[k]) / (kCells + 1);
          // 5 texels per cell: u = (0.5 + column) / 64, v = 1 - (0.5 + row) / 32, exact in float.
          uv[k] = {(0.5f + static_cast<float>(chart_column + 5 * ci)) / 64.0f,
                   1.0f - (0.5f + static_cast<float>(5 * cj)) / 32.0f};
        }
        m.mesh.triangles.push_back(t);
        m.corner_uv.push_back(uv);
        m.face_material.push_back(0);
      }
    }
  m.materials.push_back({"grey", {1, 1, 1}, 0});
  m.images.push_back({"grey.png", Image(64, 32, Rgb8{128, 128, 128})});
  return m;
}

Params texel_params(double strength) {
  Params p;
  p.rays = 64;
  p.scale = 50.0;  // 50 mm wide: 1.67 mm per texel, the texel size used
  p.strength = strength;
  return p;
}

TEST(TexelStage, TexelsAtTheSameSurfacePointOnBothSidesOfASeamAgree) {
  // A blur as wide as the ridge, so that the shading varies along the seam by several steps.
  Params p = texel_params(1.0);
  p.scattering.radius_mm = 4.0;
  const Result r = enhance(seamed_square(), p);
  ASSERT_TRUE(r.textured_mm && r.report.texture);
  EXPECT_EQ(r.report.texture->resolution, TextureResolution::texel);
  const Image& out = r.textured_mm->images[0].pixels;
  int lowest = 255, highest = 0;
  for (int row = 0; row <= 30; ++row) {
    const Rgb8 a = out.at(15, row), b = out.at(40, row);
    EXPECT_LE(std::abs(a.r - b.r), 1) << "row " << row;
    EXPECT_LE(std::abs(a.g - b.g), 1) << "row " << row;
    lowest = std::min<int>(lowest, a.r);
    highest = std::max<int>(highest, a.r);
  }
  EXPECT_GT(highest - lowest, 4) << "the shading varies along the seam";
}

TEST(TexelStage, StrengthZeroLeavesACheckerboardUnchangedAtTheTexelResolution) {
  const testing::TexturedFixture fixture = testing::TexturedFixture::bumpy_square();
  const Result r = enhance(fixture.model, texel_params(0.0));
  ASSERT_TRUE(r.textured_mm && r.report.texture);
  EXPECT_EQ(r.report.texture->resolution, TextureResolution::texel);
  EXPECT_TRUE(r.textured_mm->images[0].pixels == fixture.model.images[0].pixels);
}

TEST(TexelStage, TheReportGivesTheTexelSizeAndTheShadingPoints) {
  const testing::TexturedFixture fixture = testing::TexturedFixture::bumpy_square();
  Params p = texel_params(1.0);
  const Result texel = enhance(fixture.model, p);
  const TextureSummary& t = *texel.report.texture;
  // The texture's own texels (1.56 mm and more) are coarser than the 0.1 mm asked for.
  EXPECT_NEAR(t.texel_mm, t.images.at(0).mm_per_texel, 1e-9);
  EXPECT_LE(t.longest_edge_mm, t.texel_mm);
  EXPECT_GT(t.shading_vertices, texel.mesh_mm.vertex_count());
  EXPECT_GT(t.ao_rays, 0u);
  EXPECT_LE(t.ao_rays, (t.shading_vertices - texel.mesh_mm.vertex_count()) * 64u);
  EXPECT_EQ(t.ao_rays % 64u, 0u);
  EXPECT_EQ(t.texels_shaded, 32u * 32u);
  // Both outputs scored at the shading points; they print the same colours at strength 0 only.
  ASSERT_TRUE(t.detail_score && t.vertex_detail_score);
  EXPECT_GT(t.detail_score->enhanced, t.detail_score->plain);
  EXPECT_EQ(t.detail_score->plain, t.vertex_detail_score->plain);
  const Result flat = enhance(fixture.model, texel_params(0.0));
  EXPECT_EQ(flat.report.texture->detail_score->enhanced,
            flat.report.texture->vertex_detail_score->enhanced);
  EXPECT_EQ(flat.report.texture->detail_score->enhanced, flat.report.texture->detail_score->plain);
  p.texture.resolution = TextureResolution::vertex;
  const Result vertex = enhance(fixture.model, p);
  EXPECT_EQ(vertex.report.texture->resolution, TextureResolution::vertex);
  EXPECT_EQ(vertex.report.texture->shading_vertices, 0u);
}

/// The bumpy square with a 128 x 128 checkerboard: 0.39 mm texels at 50 mm, about 30 000
/// shading points in more faces than one thread's share of the refinement and more rows than
/// one band of the rasterisation.
TexturedMesh finely_textured_square() {
  TexturedMesh m = testing::TexturedFixture::bumpy_square().model;
  m.images[0].pixels = testing::checkerboard(128, 8, {200, 180, 160}, {120, 100, 90});
  return m;
}

TEST(TexelStage, OneThreadGivesTheSameTextureAsSeveral) {
  const TexturedMesh model = finely_textured_square();
  RunControl one, several;
  one.threads = 1;
  several.threads = 4;
  const Result a = enhance(model, texel_params(1.0), one);
  const Result b = enhance(model, texel_params(1.0), several);
  ASSERT_TRUE(a.textured_mm && b.textured_mm);
  EXPECT_GT(a.report.texture->shading_vertices, 20000u);
  EXPECT_EQ(a.report.texture->shading_vertices, b.report.texture->shading_vertices);
  EXPECT_TRUE(a.textured_mm->images[0].pixels == b.textured_mm->images[0].pixels);
}

TEST(TexelStage, ProgressRisesFromZeroToOne) {
  std::vector<double> seen;
  RunControl control;
  control.on_progress = [&](Stage stage, double fraction) {
    if (stage == Stage::texture) seen.push_back(fraction);
  };
  enhance(finely_textured_square(), texel_params(1.0), control);
  ASSERT_GT(seen.size(), 10u) << "the occlusion's own progress shows";
  EXPECT_EQ(seen.front(), 0.0);
  EXPECT_EQ(seen.back(), 1.0);
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
}

TEST(TexelStage, CancelStopsInsideTheOcclusion) {
  std::stop_source stop;
  RunControl control;
  control.stop = stop.get_token();
  double last = 0;
  control.on_progress = [&](Stage stage, double fraction) {
    if (stage != Stage::texture) return;
    last = fraction;
    if (fraction > 0.1) stop.request_stop();
  };
  EXPECT_THROW(enhance(finely_textured_square(), texel_params(1.0), control), Canceled);
  // The occlusion runs from 5 to 90 %: it stopped before its end, so no later step ran.
  EXPECT_LT(last, 0.5);
}

/// A plate 20 x 20 mm of two triangles: edges 20 mm, forty times a 0.5 mm blur radius.
TexturedMesh coarse_plate() {
  TexturedMesh m;
  m.mesh.positions = {{0, 0, 0}, {20, 0, 0}, {20, 20, 0}, {0, 20, 0}};
  m.mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
  for (const Triangle& t : m.mesh.triangles) {
    std::array<TexCoord, 3> uv{};
    for (std::size_t k = 0; k < 3; ++k)
      uv[k] = {m.mesh.positions[t[k]].x / 20.0f, m.mesh.positions[t[k]].y / 20.0f};
    m.corner_uv.push_back(uv);
    m.face_material.push_back(0);
  }
  m.materials.push_back({"grey", {1, 1, 1}, std::nullopt});
  return m;
}

/// The largest difference, over the shading points in the plate's middle, between the blur of
/// a step (1 for x < 10 mm) and the analytic profile of a Gaussian of sigma = radius across a
/// straight step: (1/2) erfc((x - 10) / (sqrt 2 sigma)).
double step_profile_error(const TexelMeshes& meshes, double radius_mm) {
  const TriangleMesh& fine = meshes.shading.mesh;
  std::vector<float> step(fine.vertex_count());
  for (std::size_t v = 0; v < step.size(); ++v) step[v] = fine.positions[v].x < 10.0f ? 1.0f : 0.0f;
  const HeatDiffusion heat(meshes.blur.mesh);
  const std::vector<float> blurred =
      blur_at_shading_points(meshes, step, std::vector<float>(meshes.blur.mesh.vertex_count(), 0),
                             [&](std::span<const float> f) { return heat.blur(f, radius_mm); });
  double worst = 0;
  for (std::size_t v = 0; v < step.size(); ++v) {
    const Vec3f& p = fine.positions[v];
    if (p.y < 5 || p.y > 15 || p.x < 6 || p.x > 14) continue;
    const double want = 0.5 * std::erfc((p.x - 10.0) / (std::sqrt(2.0) * radius_mm));
    worst = std::max(worst, std::abs(blurred[v] - want));
  }
  return worst;
}

TEST(TexelStage, TheBlurKeepsItsWidthInMmOnAMeshCoarserThanTheRadius) {
  const TexturedMesh plate = coarse_plate();
  constexpr double kRadius = 1.0;
  // As the stage makes them: the blur mesh's edges at most the radius, shading points 0.25 mm
  // apart. The floor is the heat scheme's own error (scattering.h): 0.037 blurred on the
  // shading mesh itself; 0.036 here.
  const TexelMeshes meshes = texel_meshes(plate, 0.25, kRadius * kBlurEdgePerRadius, 1000000);
  EXPECT_LT(step_profile_error(meshes, kRadius), 0.045);
  // Blurred on the plate's own four vertices instead, the step spreads over the whole plate
  // (0.48).
  const TexelMeshes on_input = texel_meshes(plate, 0.25, 0.0, 1000000);
  EXPECT_EQ(on_input.blur.mesh.vertex_count(), 4u);
  EXPECT_GT(step_profile_error(on_input, kRadius), 0.3);
}

}  // namespace
}  // namespace countershade