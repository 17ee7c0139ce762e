#pragma once
// The texture step of a textured run: the per-vertex shading factor (of the cleaned, placed
// mesh) carried back to the input's vertices, the input's images counter-shaded with it, and
// the output mesh -- the placed mesh with each triangle's texture coordinates and material --
// with its report figures (texels shaded, mm per texel at the printed size).

#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "engine/base/mesh.h"
#include "engine/base/textured_mesh.h"
#include "engine/pipeline/enhance_report.h"

namespace countershade {

struct TextureStage {
  TexturedMesh mesh_mm;  // mesh_mm's vertices and triangles; images counter-shaded
  TextureSummary summary;
};

/// input: the textured mesh as read; mesh_mm: it cleaned and placed (prepare_mesh keeps the
/// order of the faces it keeps and of their corners), source_vertex its vertices' input
/// indices; gain: the shading factor per vertex of mesh_mm (engine/shading/texture_shading.h).
TextureStage shade_texture(const TexturedMesh& input, const TriangleMesh& mesh_mm,
                           std::span<const std::uint32_t> source_vertex,
                           std::span<const float> gain);

/// The PNG files a textured VRML output refers to, beside it: OUT.png for one image,
/// OUT_1.png, OUT_2.png ... for several.
std::vector<std::filesystem::path> texture_files(const std::filesystem::path& output,
                                                 std::size_t images);

}  // namespace countershade
