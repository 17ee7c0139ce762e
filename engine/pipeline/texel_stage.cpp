#include "engine/pipeline/texel_stage.h"

#include <algorithm>
#include <chrono>
#include <string>

#include "engine/base/errors.h"
#include "engine/shading/convexity_glow.h"
#include "engine/shading/counter_shading.h"
#include "engine/shading/texture_shading.h"

namespace countershade {
namespace {

std::vector<Vec3f> interpolate_normals(std::span<const VertexBlend> blend,
                                       std::span<const Vec3f> normals) {
  std::vector<Vec3f> out(blend.size());
  for (std::size_t v = 0; v < blend.size(); ++v) {
    const VertexBlend& b = blend[v];
    const Vec3f n = normals[b.vertex[0]] * b.weight[0] + normals[b.vertex[1]] * b.weight[1] +
                    normals[b.vertex[2]] * b.weight[2];
    // Opposite normals (a sheet's two sides meeting at one vertex) cancel: such a point has
    // no outside to trace from, and stays lit as an isolated vertex does.
    const float length = norm(n);
    out[v] = length > 1e-6f ? n * (1.0f / length) : Vec3f{};
  }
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

/// The fine field's mean over each input vertex's hat function (area-weighted), so that the
/// blur on the input mesh sees the detail between its vertices; a vertex no shading vertex
/// touches keeps its fallback.
std::vector<float> project(const RefinedMesh& refined, std::span<const float> fine,
                           std::span<const float> fallback) {
  const std::vector<double> area = lumped_areas(refined.mesh);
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

TexelShading texel_shading(const TexelShadingInputs& in, const RunControl& control) {
  if (!in.mesh_mm || !in.scene || !in.blur)
    throw Error("texel_shading: the mesh, its ray scene and the blur are required");
  const TexturedMesh& m = *in.mesh_mm;
  if (in.normals.size() != m.mesh.vertex_count() || in.vertex_ao.size() != m.mesh.vertex_count())
    throw Error("texel_shading: " + std::to_string(in.normals.size()) + " normals and " +
                std::to_string(in.vertex_ao.size()) + " AO values for " +
                std::to_string(m.mesh.vertex_count()) + " vertices");
  TexelShading out;
  out.texel_mm = in.texel_mm;
  out.refined = refine_edges(m.mesh, m.corner_uv, m.face_material,
                             {.max_edge = in.texel_mm, .max_vertices = in.max_vertices});
  control.checkpoint();
  const std::vector<Vec3f> normals = interpolate_normals(out.refined.blend, in.normals);
  const auto start = std::chrono::steady_clock::now();
  out.ao = ambient_occlusion(*in.scene, out.refined.mesh.positions, normals, in.ao, control);
  out.ao_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  out.rays = out.ao.size() * static_cast<std::size_t>(in.ao.rays);

  out.blurred = interpolate(out.refined.blend, in.blur(project(out.refined, out.ao, in.vertex_ao)));
  std::vector<float> seen = out.blurred;
  if (in.print_with_glow) {
    const std::vector<float> glow =
        in.glow.empty() ? std::vector<float>{} : interpolate(out.refined.blend, in.glow);
    const std::vector<float> thin =
        in.thin.empty() ? std::vector<float>{} : interpolate(out.refined.blend, in.thin);
    seen = print_shading(out.blurred, glow, thin);
  }
  out.gain =
      shading_gain(restored_occlusion(out.ao, out.blurred, in.occlusion_share), seen, in.shading);
  return out;
}

}  // namespace countershade
