#include "engine/pipeline/texture_stage.h"

#include <cmath>

#include "engine/base/errors.h"
#include "engine/shading/texture_shading.h"

namespace countershade {
namespace {

/// For each triangle of mesh_mm, the input triangle it came from. prepare_mesh keeps faces
/// in order with their corners, so the kept faces are a subsequence of the input's, found by
/// one greedy pass (a removed duplicate matches its kept twin, which has the same corners).
std::vector<std::size_t> source_faces(const TriangleMesh& input, const TriangleMesh& mesh_mm,
                                      std::span<const std::uint32_t> source_vertex) {
  std::vector<std::size_t> source(mesh_mm.triangle_count());
  std::size_t f = 0;
  for (std::size_t t = 0; t < mesh_mm.triangle_count(); ++t) {
    const Triangle& kept = mesh_mm.triangles[t];
    const Triangle want{source_vertex[kept[0]], source_vertex[kept[1]], source_vertex[kept[2]]};
    while (f < input.triangle_count() && input.triangles[f] != want) ++f;
    if (f == input.triangle_count())
      throw Error("shade_texture: triangle " + std::to_string(t) +
                  " of the cleaned mesh matches no input triangle");
    source[t] = f++;
  }
  return source;
}

}  // namespace

TexturedMesh place_texture(const TexturedMesh& input, const TriangleMesh& mesh_mm,
                           std::span<const std::uint32_t> source_vertex) {
  TexturedMesh out;
  out.mesh.positions = mesh_mm.positions;
  out.mesh.triangles = mesh_mm.triangles;
  out.materials = input.materials;
  for (const std::size_t f : source_faces(input.mesh, mesh_mm, source_vertex)) {
    out.corner_uv.push_back(input.corner_uv[f]);
    out.face_material.push_back(input.face_material[f]);
  }
  out.images = input.images;
  return out;
}

std::vector<double> mm_per_texel(const TexturedMesh& m) {
  std::vector<double> area_mm2(m.images.size(), 0.0), area_texels(m.images.size(), 0.0);
  for (std::size_t t = 0; t < m.mesh.triangle_count(); ++t) {
    const auto& image = m.materials[m.face_material[t]].image;
    if (!image) continue;
    const Triangle& tri = m.mesh.triangles[t];
    const Vec3f& a = m.mesh.positions[tri[0]];
    area_mm2[*image] +=
        0.5 * norm(cross(m.mesh.positions[tri[1]] - a, m.mesh.positions[tri[2]] - a));
    const auto& uv = m.corner_uv[t];
    const double uv_area = 0.5 * std::abs((uv[1].u - uv[0].u) * (uv[2].v - uv[0].v) -
                                          (uv[2].u - uv[0].u) * (uv[1].v - uv[0].v));
    const Image& pixels = m.images[*image].pixels;
    area_texels[*image] += uv_area * pixels.width() * pixels.height();
  }
  std::vector<double> size(m.images.size(), 0.0);
  for (std::size_t i = 0; i < size.size(); ++i)
    if (area_texels[i] > 0) size[i] = std::sqrt(area_mm2[i] / area_texels[i]);
  return size;
}

namespace {

/// The stage's result: placed with its shaded images, and the figures of the shading.
TextureStage finish(TexturedMesh placed, TextureShading shaded) {
  TextureStage stage;
  for (std::size_t i = 0; i < placed.images.size(); ++i)
    placed.images[i].pixels = std::move(shaded.images[i]);
  const std::vector<double> texel_mm = mm_per_texel(placed);
  for (std::size_t i = 0; i < placed.images.size(); ++i)
    stage.summary.images.push_back({placed.images[i].file, placed.images[i].pixels.width(),
                                    placed.images[i].pixels.height(), texel_mm[i]});
  stage.summary.texels_shaded = shaded.texels_shaded;
  stage.summary.texels_clamped = shaded.texels_clamped;
  stage.summary.triangles_skipped = shaded.triangles_skipped;
  stage.mesh_mm = std::move(placed);
  return stage;
}

}  // namespace

TextureStage shade_texture(TexturedMesh placed, std::span<const float> gain,
                           const RunControl& control) {
  TextureShading shaded = shade_textures(placed, gain, control);
  return finish(std::move(placed), std::move(shaded));
}

TextureStage shade_texture(const TexturedMesh& input, const TriangleMesh& mesh_mm,
                           std::span<const std::uint32_t> source_vertex,
                           std::span<const float> gain) {
  return shade_texture(place_texture(input, mesh_mm, source_vertex), gain);
}

TextureStage shade_texture(TexturedMesh placed, TexelShading texels, const RunControl& control) {
  // The refined mesh borrows placed's materials and images for the rasterisation.
  const std::size_t shading_vertices = texels.refined.mesh.vertex_count();
  TexturedMesh refined;
  refined.mesh = std::move(texels.refined.mesh);
  refined.corner_uv = std::move(texels.refined.corner_uv);
  refined.face_material = std::move(texels.refined.face_material);
  refined.materials = placed.materials;
  refined.images = std::move(placed.images);
  TextureShading shaded = shade_textures(refined, texels.gain, control);
  placed.images = std::move(refined.images);
  TextureStage stage = finish(std::move(placed), std::move(shaded));
  TextureSummary& s = stage.summary;
  s.resolution = TextureResolution::texel;
  s.texel_mm = texels.texel_mm;
  s.longest_edge_mm = texels.refined.longest_edge;
  s.shading_vertices = shading_vertices;
  s.budget_reached = texels.refined.budget_reached;
  s.ao_rays = texels.rays;
  s.ao_rays_per_second =
      texels.ao_seconds > 0 ? static_cast<double>(texels.rays) / texels.ao_seconds : 0.0;
  s.blur_vertices = texels.blur_vertices;
  s.detail_score = texels.detail_score;
  s.vertex_detail_score = texels.vertex_detail_score;
  s.detail_score_seconds = texels.detail_score_seconds;
  return stage;
}

std::vector<std::filesystem::path> texture_files(const std::filesystem::path& output,
                                                 std::size_t images) {
  std::vector<std::filesystem::path> files;
  const std::string stem = output.stem().string();
  for (std::size_t i = 0; i < images; ++i) {
    const std::string suffix = images == 1 ? "" : "_" + std::to_string(i + 1);
    files.push_back(output.parent_path() / (stem + suffix + ".png"));
  }
  return files;
}

}  // namespace countershade
