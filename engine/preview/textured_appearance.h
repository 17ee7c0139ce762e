#pragma once
// What a preview of a textured result shows at each ray hit: the texel that the hit's texture
// coordinate lands on, not a colour interpolated between vertices, so a preview shows the
// texture's detail at the texture's resolution, as the printer prints it. The hit's barycentric
// coordinates give its UV (from the triangle's corners) and its light (from the triangle's
// vertices); the image is sampled bilinearly in linear light, multiplied by the light and
// encoded back as the image's 8-bit codes, as engine/shading/texture_shading.h multiplies
// texels by the counter-shading. A triangle whose material has no image shows the per-vertex
// appearance, as an untextured preview does (the vertex colours the outputs give it).

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "engine/base/color.h"
#include "engine/base/textured_mesh.h"

namespace countershade {

struct TexturedAppearance {
  /// Texture coordinates and material per triangle of the rendered mesh (its mesh and images
  /// are not read here).
  const TexturedMesh* uvs = nullptr;
  /// One per uvs->images: the scan's own (plain, opaque) or the counter-shaded (enhanced, color).
  std::span<const TextureImage> images;
  /// Whether the material's factor multiplies the image: the scan's images do not carry it,
  /// the counter-shaded ones have it multiplied in already.
  bool times_factor = false;
  /// Per vertex, what the print shows per unit of albedo: the print shading (plain,
  /// enhanced), the irradiance (opaque) or 1 (color).
  std::vector<float> light;
  /// Per vertex, the untextured appearance of the same kind, for triangles without an image.
  std::vector<Color3f> vertex_colors;
};

/// Throws Error naming what does not fit a mesh of this many vertices and triangles.
void check_textured_appearance(const TexturedAppearance& appearance, std::size_t vertices,
                               std::size_t triangles);

/// The displayed colour ([0, 1]: 8-bit codes / 255) of triangle t (of `triangles`, the
/// rendered mesh's) at Embree's barycentrics (u, v): the hit is (1 - u - v) p0 + u p1 + v p2.
/// The appearance must have passed check_textured_appearance for that mesh.
Color3f textured_color(const TexturedAppearance& appearance, std::span<const Triangle> triangles,
                       std::uint32_t t, float u, float v);

}  // namespace countershade
