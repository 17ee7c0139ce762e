#include "engine/pipeline/texel_stage.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "engine/base/errors.h"
#include "engine/numerical/scattering.h"
#include "engine/shading/convexity_glow.h"
#include "engine/shading/counter_shading.h"
#include "engine/shading/texture_sampling.h"
#include "engine/shading/texture_shading.h"

namespace countershade {
namespace {

/// The normals at the refined vertices, interpolated from the input's.
std::vector<Vec3f> interpolate_normals(std::span<const VertexBlend> blend,
                                       std::span<const Vec3f> normals) {
  std::vector<Vec3f> out(blend.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blend.size(), 8192),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t v = r.begin(); v < r.end(); ++v) {
                        const VertexBlend& b = blend[v];
                        const Vec3f n = normals[b.vertex[0]] * b.weight[0] +
                                        normals[b.vertex[1]] * b.weight[1] +
                                        normals[b.vertex[2]] * b.weight[2];
                        // Opposite normals (a sheet's two sides meeting at one vertex)
                        // cancel: such a point has no outside to trace from, and stays lit
                        // as an isolated vertex does.
                        const float length = norm(n);
                        out[v] = length > 1e-6f ? n * (1.0f / length) : Vec3f{};
                      }
                    });
  return out;
}

/// Lumped areas of the refined mesh's vertices: a third of each incident triangle's area.
std::vector<double> lumped_areas(const TriangleMesh& mesh) {
  std::vector<double> area(mesh.vertex_count(), 0.0);
  for (const Triangle& t : mesh.triangles) {
    const Vec3f& a = mesh.positions[t[0]];
    const double third = norm(cross(mesh.positions[t[1]] - a, mesh.positions[t[2]] - a)) / 6.0;
    for (const std::uint32_t v : t) area[v] += third;
  }
  return area;
}

/// The fine field's mean over each coarse vertex's hat function (area-weighted), so that the
/// blur on the coarse mesh sees the detail between its vertices; a vertex no shading vertex
/// touches keeps its fallback. area: lumped_areas(refined.mesh).
std::vector<float> project(const RefinedMesh& refined, std::span<const double> area,
                           std::span<const float> fine, std::span<const float> fallback) {
  std::vector<double> sum(fallback.size(), 0.0), weight(fallback.size(), 0.0);
  for (std::size_t r = 0; r < refined.blend.size(); ++r)
    for (std::size_t k = 0; k < 3; ++k) {
      const double w = area[r] * refined.blend[r].weight[k];
      sum[refined.blend[r].vertex[k]] += w * fine[r];
      weight[refined.blend[r].vertex[k]] += w;
    }
  std::vector<float> out(fallback.begin(), fallback.end());
  for (std::size_t v = 0; v < out.size(); ++v)
    if (weight[v] > 0) out[v] = static_cast<float>(sum[v] / weight[v]);
  return out;
}

}  // namespace

double finest_texel_mm(std::span<const double> mm_per_texel) {
  double finest = 0;
  for (const double mm : mm_per_texel)
    if (mm > 0 && (finest == 0 || mm < finest)) finest = mm;
  return finest;
}

TexelMeshes texel_meshes(const TexturedMesh& mesh_mm, double texel_mm, double blur_edge_mm,
                         std::size_t max_vertices, const RunControl& control) {
  TexelMeshes out;
  // An edge limit longer than every edge leaves mesh_mm as it is.
  const double blur_edge = blur_edge_mm > 0 ? blur_edge_mm : std::numeric_limits<double>::max();
  out.blur = refine_edges(mesh_mm.mesh, mesh_mm.corner_uv, mesh_mm.face_material,
                          {.max_edge = blur_edge, .max_vertices = max_vertices}, control);
  out.shading = refine_edges(out.blur.mesh, out.blur.corner_uv, out.blur.face_material,
                             {.max_edge = texel_mm, .max_vertices = max_vertices}, control);
  return out;
}

std::vector<float> blur_at_shading_points(
    const TexelMeshes& meshes, std::span<const float> fine, std::span<const float> fallback,
    const std::function<std::vector<float>(std::span<const float>)>& blur) {
  const std::vector<double> area = lumped_areas(meshes.shading.mesh);
  return interpolate(meshes.shading.blend, blur(project(meshes.shading, area, fine, fallback)));
}

namespace {

/// The shading mesh's refinement passes, coarse to fine: the blur mesh's, then the shading
/// mesh's own, each a range of vertices whose parents (the edge each split) come before it.
struct Passes {
  std::vector<std::pair<std::size_t, std::size_t>> ranges;
  std::size_t blur_begin = 0, shading_begin = 0;
  const TexelMeshes* meshes = nullptr;

  std::array<std::uint32_t, 2> parents(std::size_t v) const {
    return v < shading_begin ? meshes->blur.parents[v - blur_begin]
                             : meshes->shading.parents[v - shading_begin];
  }
};

Passes passes_of(const TexelMeshes& meshes, std::size_t inputs) {
  Passes p;
  p.meshes = &meshes;
  p.blur_begin = inputs;
  p.shading_begin = meshes.blur.mesh.vertex_count();
  std::size_t begin = inputs;
  for (const auto* mesh : {&meshes.blur, &meshes.shading})
    for (const std::size_t end : mesh->pass_end) {
      p.ranges.emplace_back(begin, end);
      begin = end;
    }
  return p;
}

/// Occlusion at every shading vertex, coarse to fine. Input vertices keep the vertex path's
/// (the same points, normals and options). A pass's vertex is traced when it splits an input
/// edge, or when the edge it splits has an end whose traced value differed from the mean of
/// its own edge's ends by more than `tolerance`; the others are that mean, the linear
/// interpolation. So occlusion is traced finely only where it is not linear between the
/// points one level up (tolerance 0: everywhere). Each pass's rays have a seed of their own,
/// so that their directions do not repeat another pass's. The decisions depend on the traced
/// values only, so the result does not depend on the thread count.
std::vector<float> shading_point_occlusion(const TexelShadingInputs& in, const TexelMeshes& meshes,
                                           std::span<const Vec3f> normals, double tolerance,
                                           const RunControl& control, std::size_t& traced) {
  const TriangleMesh& shading = meshes.shading.mesh;
  const std::size_t inputs = in.vertex_ao.size(), total = shading.vertex_count();
  const Passes passes = passes_of(meshes, inputs);
  std::vector<float> ao(in.vertex_ao.begin(), in.vertex_ao.end());
  ao.resize(total);
  std::vector<std::uint8_t> rough(total, 0);  // traced, and off the interpolation
  traced = 0;
  for (std::size_t k = 0; k < passes.ranges.size(); ++k) {
    // Not a structured binding: the lambdas below capture them.
    const std::size_t begin = passes.ranges[k].first, end = passes.ranges[k].second;
    // The interpolation everywhere, and which points to trace: parents come from earlier
    // passes, so the pass's points are independent of each other.
    std::vector<std::uint8_t> wanted(end - begin);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(begin, end, 8192),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t v = r.begin(); v < r.end(); ++v) {
                          const auto [a, b] = passes.parents(v);
                          ao[v] = 0.5f * (ao[a] + ao[b]);
                          wanted[v - begin] =
                              tolerance <= 0 || (a < inputs && b < inputs) || rough[a] || rough[b];
                        }
                      });
    std::vector<std::uint32_t> trace;
    for (std::size_t v = begin; v < end; ++v)
      if (wanted[v - begin]) trace.push_back(static_cast<std::uint32_t>(v));
    std::vector<Vec3f> positions(trace.size()), directions(trace.size());
    tbb::parallel_for(std::size_t{0}, trace.size(), [&](std::size_t i) {
      positions[i] = shading.positions[trace[i]];
      directions[i] = normals[trace[i]];
    });
    AoOptions options = in.ao;
    options.seed = (options.seed + k + 1) * 0x9E3779B97F4A7C15ull;
    const double from = 0.05 + 0.85 * static_cast<double>(begin - inputs) /
                                   static_cast<double>(std::max<std::size_t>(total - inputs, 1));
    const double to = 0.05 + 0.85 * static_cast<double>(end - inputs) /
                                 static_cast<double>(std::max<std::size_t>(total - inputs, 1));
    const std::vector<float> values =
        ambient_occlusion(*in.scene, positions, directions, options,
                          progress_within(control, Stage::texture, from, to));
    tbb::parallel_for(std::size_t{0}, trace.size(), [&](std::size_t i) {
      const std::uint32_t v = trace[i];
      rough[v] = std::abs(values[i] - ao[v]) > tolerance;
      ao[v] = values[i];
    });
    traced += trace.size();
  }
  return ao;
}

/// The band's blur of each field given at the shading points, through a heat solver on the
/// blur mesh (edges up to the scattering radius, shorter than the band), as the stage's blur.
std::vector<std::vector<float>> band_blur(const TexelMeshes& meshes, std::span<const double> area,
                                          const HeatDiffusion& heat,
                                          std::span<const std::span<const float>> fields,
                                          double band_mm, const RunControl& control) {
  const std::vector<float> none(meshes.blur.mesh.vertex_count(), 0.0f);
  std::vector<std::vector<float>> coarse;
  for (const auto& f : fields) coarse.push_back(project(meshes.shading, area, f, none));
  const std::vector<std::span<const float>> views(coarse.begin(), coarse.end());
  const BlurTerm band{.radius_mm = band_mm, .weight = 1.0};
  std::vector<std::vector<float>> out;
  for (const auto& low : heat.blur_fields(views, std::span(&band, 1), control))
    out.push_back(interpolate(meshes.shading.blend, low));
  return out;
}

/// Both outputs' detail scores at the shading points (TexelShadingInputs::vertex_gain).
void score_outputs(const TexelShadingInputs& in, const TexelMeshes& meshes,
                   std::span<const VertexBlend> on_input, const HeatDiffusion& heat,
                   const RunControl& control, TexelShading& out) {
  const auto start = std::chrono::steady_clock::now();
  // The scan's colours at the shading points: the shading mesh with mesh_mm's images.
  TexturedMesh points;
  points.mesh.positions = meshes.shading.mesh.positions;
  points.mesh.triangles = meshes.shading.mesh.triangles;
  points.corner_uv = meshes.shading.corner_uv;
  points.face_material = meshes.shading.face_material;
  points.materials = in.mesh_mm->materials;
  points.images = in.mesh_mm->images;
  const std::vector<Color3f> base = vertex_colors_from_texture(points);
  const std::vector<double> area = lumped_areas(meshes.shading.mesh);
  constexpr double kBandMm = DetailScoreInputs{}.band_mm;
  const auto low_pass = [&](std::span<const std::span<const float>> fields) {
    return band_blur(meshes, area, heat, fields, kBandMm, control);
  };
  out.detail_score =
      texture_detail_score(area, out.ao, out.shading, base, out.gain, low_pass, kBandMm);
  out.vertex_detail_score = texture_detail_score(
      area, out.ao, out.shading, base, interpolate(on_input, in.vertex_gain), low_pass, kBandMm);
  out.detail_score_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

TexelShading texel_shading(const TexelShadingInputs& in, const RunControl& control) {
  if (!in.mesh_mm || !in.scene || !in.blur)
    throw Error("texel_shading: the mesh, its ray scene and the blur are required");
  const TexturedMesh& m = *in.mesh_mm;
  if (in.normals.size() != m.mesh.vertex_count() || in.vertex_ao.size() != m.mesh.vertex_count())
    throw Error("texel_shading: " + std::to_string(in.normals.size()) + " normals and " +
                std::to_string(in.vertex_ao.size()) + " AO values for " +
                std::to_string(m.mesh.vertex_count()) + " vertices");
  const auto report = [&](double fraction) {
    if (control.on_progress) control.on_progress(Stage::texture, fraction);
  };
  report(0.0);
  TexelShading out;
  out.texel_mm = in.texel_mm;
  // The blur mesh is never finer than the shading points: the fine field is only known there.
  const double blur_edge =
      in.blur_radius_mm > 0 ? std::max(in.blur_radius_mm * kBlurEdgePerRadius, in.texel_mm) : 0.0;
  TexelMeshes meshes = texel_meshes(m, in.texel_mm, blur_edge, in.max_vertices, control);
  out.blur_vertices = meshes.blur.mesh.vertex_count();
  // The shading mesh's blends over mesh_mm's vertices, for the fields the vertex path gives.
  const std::vector<VertexBlend> on_input = compose(meshes.shading.blend, meshes.blur.blend);
  const std::vector<Vec3f> normals = interpolate_normals(on_input, in.normals);
  report(0.05);

  const auto start = std::chrono::steady_clock::now();
  // Twice the sampling noise of one point's estimate (at most 1 / (2 sqrt(rays)), for an
  // accessibility of 1/2): a point off the interpolation by more shows detail, not noise.
  const double tolerance = in.adaptive ? 1.0 / std::sqrt(static_cast<double>(in.ao.rays)) : 0.0;
  out.ao = shading_point_occlusion(in, meshes, normals, tolerance, control, out.traced_points);
  out.ao_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  out.rays = out.traced_points * static_cast<std::size_t>(in.ao.rays);

  // The blur's own progress would report a second scattering stage: it keeps only the stop.
  RunControl quiet;
  quiet.stop = control.stop;
  quiet.threads = control.threads;
  const bool own_blur_mesh = meshes.blur.mesh.vertex_count() != m.mesh.vertex_count();
  std::optional<HeatDiffusion> heat;
  if (own_blur_mesh) heat.emplace(meshes.blur.mesh);
  const auto blur = [&](std::span<const float> field) {
    if (heat) return heat->blur(field, in.blur_radius_mm, quiet);
    return in.blur(field);
  };
  out.blurred =
      blur_at_shading_points(meshes, out.ao, interpolate(meshes.blur.blend, in.vertex_ao), blur);
  control.checkpoint();
  report(0.93);

  const std::vector<float> glow =
      in.glow.empty() ? std::vector<float>{} : interpolate(on_input, in.glow);
  const std::vector<float> thin =
      in.thin.empty() ? std::vector<float>{} : interpolate(on_input, in.thin);
  out.shading = print_shading(out.blurred, glow, thin);
  out.gain = shading_gain(restored_occlusion(out.ao, out.blurred, in.occlusion_share),
                          in.print_with_glow ? out.shading : out.blurred, in.shading);
  if (!in.vertex_gain.empty()) {
    if (!heat) heat.emplace(meshes.blur.mesh);
    score_outputs(in, meshes, on_input, *heat, quiet, out);
    report(0.97);
  }
  out.refined = std::move(meshes.shading);
  out.refined.blend = on_input;
  return out;
}

}  // namespace countershade
