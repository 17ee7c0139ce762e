// Does the texture output's higher detail score (texel_bench, the report's
// texture.texels.detail_score) come from detail or from fitting its own occlusion's noise?
// Within a run both outputs are scored against the occlusion the texture's gain was made
// from, sampling noise included, which the texture can follow and the vertex output cannot.
// Here the gains of a run (seed 1) are scored against the occlusion traced again everywhere
// with another seed, at the same shading points. The bunny (4096 x 4096 box atlas, texel
// 0.1 mm, Params' default light and 256 rays) with a simpler print model than the pipeline's:
// the blur alone, no convexity glow. A plain program that prints the scores.
//
//   texel_noise_check [HEIGHT_MM]   (50 by default)
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "engine/ao/ambient_occlusion.h"
#include "engine/ao/ray_scene.h"
#include "engine/geometry/vertex_normals.h"
#include "engine/io/mesh_reader.h"
#include "engine/numerical/scattering.h"
#include "engine/pipeline/params.h"
#include "engine/pipeline/texel_stage.h"
#include "engine/shading/texture_sampling.h"
#include "engine/shading/texture_shading.h"
#include "support/textured_fixtures.h"

namespace cs = countershade;

int main(int argc, char** argv) {
  const double height = argc > 1 ? std::atof(argv[1]) : 50.0;
  cs::TriangleMesh mesh =
      cs::read_mesh(std::filesystem::path(COUNTERSHADE_SHARED_MESHES) / "stanford-bunny.obj").mesh;
  float lo = 1e30f, hi = -1e30f;
  for (auto& p : mesh.positions) {
    lo = std::min(lo, p.y);
    hi = std::max(hi, p.y);
  }
  const float s = static_cast<float>(height) / (hi - lo);
  for (auto& p : mesh.positions) p = p * s;
  const cs::TexturedMesh textured = cs::testing::box_atlas(mesh, 4096);
  const auto normals = cs::vertex_normals(textured.mesh, cs::NormalWeighting::angle);
  const cs::RayScene scene(cs::shared_ray_device(), textured.mesh.positions,
                           textured.mesh.triangles);
  cs::AoOptions ao = cs::Params{}.ao_options();
  const cs::HeatDiffusion heat(textured.mesh);
  cs::ShadingOptions shading;  // defaults: optimised amplitude, strength 1
  // One run's vertex path (occlusion, its blur, the gain) and texel stage, for a seed.
  struct Run {
    std::vector<float> vertex_ao, vertex_gain;
    cs::TexelShading texels;
  };
  const auto run = [&](std::uint64_t seed, bool adaptive) {
    Run r;
    ao.seed = seed;
    r.vertex_ao = cs::ambient_occlusion(scene, textured.mesh.positions, normals, ao);
    r.vertex_gain = cs::shading_gain(r.vertex_ao, heat.blur(r.vertex_ao, 0.5), shading);
    cs::TexelShadingInputs in;
    in.mesh_mm = &textured;
    in.normals = normals;
    in.scene = &scene;
    in.ao = ao;
    in.vertex_ao = r.vertex_ao;
    in.blur = [&](std::span<const float> f) { return heat.blur(f, 0.5); };
    in.blur_radius_mm = 0.5;
    in.shading = shading;
    in.texel_mm = 0.1;
    in.adaptive = adaptive;
    in.vertex_gain = r.vertex_gain;
    r.texels = cs::texel_shading(in);
    return r;
  };
  const Run adaptive = run(1, true);
  const cs::TexelShading& a = adaptive.texels;
  std::printf(
      "self-referenced (seed 1, adaptive): vertex %.4f texture %.4f plain %.4f traced %zu\n",
      a.vertex_detail_score->enhanced, a.detail_score->enhanced, a.detail_score->plain,
      a.traced_points);
  const Run everywhere = run(1, false);
  const cs::TexelShading& full = everywhere.texels;
  std::printf("self-referenced (seed 1, everywhere): vertex %.4f texture %.4f\n",
              full.vertex_detail_score->enhanced, full.detail_score->enhanced);
  const Run reference = run(7, false);  // independent, traced everywhere
  const cs::TexelShading& ref = reference.texels;
  // Score a's and full's gains against ref's occlusion and shading at the same points.
  const cs::TexelMeshes meshes = cs::texel_meshes(textured, 0.1, 0.5, 2000000);
  if (meshes.shading.mesh.vertex_count() != ref.ao.size()) {
    std::printf("mismatch\n");
    return 1;
  }
  const cs::HeatDiffusion coarse(meshes.blur.mesh);
  const std::vector<float> none(meshes.blur.mesh.vertex_count(), 0.0f);
  cs::DetailLowPass low = [&](std::span<const std::span<const float>> fields) {
    std::vector<std::vector<float>> out;
    for (const auto& f : fields)
      out.push_back(cs::blur_at_shading_points(
          meshes, f, none, [&](std::span<const float> g) { return coarse.blur(g, 1.0); }));
    return out;
  };
  cs::TexturedMesh points;
  points.mesh = meshes.shading.mesh;
  points.corner_uv = meshes.shading.corner_uv;
  points.face_material = meshes.shading.face_material;
  points.materials = textured.materials;
  points.images = textured.images;
  const auto base = cs::vertex_colors_from_texture(points);
  std::vector<double> area(ref.ao.size(), 0.0);
  for (const auto& t : points.mesh.triangles) {
    const auto& p0 = points.mesh.positions[t[0]];
    const double third =
        norm(cross(points.mesh.positions[t[1]] - p0, points.mesh.positions[t[2]] - p0)) / 6.0;
    for (auto v : t) area[v] += third;
  }
  const std::vector<cs::VertexBlend>& on_input = a.refined.blend;
  auto score = [&](std::span<const float> gain) {
    return cs::texture_detail_score(area, ref.ao, ref.shading, base, gain, low).enhanced;
  };
  std::printf("against an independent fine AO (seed 7, everywhere), height %g mm:\n", height);
  std::printf("  plain %.4f\n", cs::texture_detail_score(area, ref.ao, ref.shading, base,
                                                         std::vector<float>(area.size(), 1.0f), low)
                                    .enhanced);
  std::printf("  vertex output (seed 1) %.4f\n",
              score(cs::interpolate(on_input, adaptive.vertex_gain)));
  std::printf("  texture output, adaptive (seed 1) %.4f\n", score(a.gain));
  std::printf("  texture output, everywhere (seed 1) %.4f\n", score(full.gain));
  return 0;
}
