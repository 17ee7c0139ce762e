#pragma once
// The texture step of a textured run: the output mesh -- the placed mesh with each triangle's
// texture coordinates and material -- its images counter-shaded with a shading factor per
// vertex (of the placed mesh, or of its refinement to the texel size), and its report figures
// (texels shaded, mm per texel at the printed size, the shading's resolution).

#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "engine/base/mesh.h"
#include "engine/base/textured_mesh.h"
#include "engine/pipeline/enhance_report.h"
#include "engine/pipeline/texel_stage.h"

namespace countershade {

struct TextureStage {
  TexturedMesh mesh_mm;  // mesh_mm's vertices and triangles; images counter-shaded
  TextureSummary summary;
};

/// input's texture coordinates and materials on mesh_mm, the input cleaned and placed
/// (prepare_mesh keeps the order of the faces it keeps and of their corners; source_vertex
/// gives its vertices' input indices), with the input's images as read.
TexturedMesh place_texture(const TexturedMesh& input, const TriangleMesh& mesh_mm,
                           std::span<const std::uint32_t> source_vertex);

/// At the vertices' resolution: placed's images counter-shaded with gain, the shading factor
/// per vertex of placed (engine/shading/texture_shading.h), interpolated to the texels.
TextureStage shade_texture(TexturedMesh placed, std::span<const float> gain,
                           const RunControl& control = {});
/// The same from the input as read (place_texture, then the above).
TextureStage shade_texture(const TexturedMesh& input, const TriangleMesh& mesh_mm,
                           std::span<const std::uint32_t> source_vertex,
                           std::span<const float> gain);
/// At the texels' resolution: placed's images counter-shaded with the gain of its refined
/// mesh (engine/pipeline/texel_stage.h), rasterised with the refined mesh's UVs.
TextureStage shade_texture(TexturedMesh placed, TexelShading texels,
                           const RunControl& control = {});

/// Per image of m, sqrt(surface area / UV area in texels) over the triangles that use it: the
/// texel size in m's units.
std::vector<double> mm_per_texel(const TexturedMesh& m);

/// The PNG files a textured VRML output refers to, beside it: OUT.png for one image,
/// OUT_1.png, OUT_2.png ... for several.
std::vector<std::filesystem::path> texture_files(const std::filesystem::path& output,
                                                 std::size_t images);

}  // namespace countershade
