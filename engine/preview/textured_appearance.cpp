#include "engine/preview/textured_appearance.h"

#include <string>

#include "engine/base/errors.h"
#include "engine/shading/texture_sampling.h"

namespace countershade {
namespace {

void check_count(std::size_t got, std::size_t want, const char* what, const char* of) {
  if (got != want)
    throw Error(std::string("textured preview: ") + what + " has " + std::to_string(got) +
                " values for " + std::to_string(want) + " " + of);
}

/// a0 + u (a1 - a0) + v (a2 - a0): a value the same at three corners stays exactly that.
float interpolate(float a0, float a1, float a2, float u, float v) {
  return a0 + (a1 - a0) * u + (a2 - a0) * v;
}

}  // namespace

void check_textured_appearance(const TexturedAppearance& a, std::size_t vertices,
                               std::size_t triangles) {
  if (!a.uvs) throw Error("textured preview: no texture coordinates");
  check_count(a.uvs->corner_uv.size(), triangles, "corner_uv", "triangles");
  check_count(a.uvs->face_material.size(), triangles, "face_material", "triangles");
  check_count(a.images.size(), a.uvs->images.size(), "images", "images of the mesh");
  check_count(a.light.size(), vertices, "light", "vertices");
  check_count(a.vertex_colors.size(), vertices, "vertex_colors", "vertices");
  for (std::size_t t = 0; t < triangles; ++t) {
    const std::uint32_t m = a.uvs->face_material[t];
    if (m >= a.uvs->materials.size())
      throw Error("textured preview: triangle " + std::to_string(t) + " has material " +
                  std::to_string(m) + " of " + std::to_string(a.uvs->materials.size()));
  }
  for (const TextureMaterial& m : a.uvs->materials)
    if (m.image && *m.image >= a.images.size())
      throw Error("textured preview: material '" + m.name + "' names image " +
                  std::to_string(*m.image) + " of " + std::to_string(a.images.size()));
}

Color3f textured_color(const TexturedAppearance& a, std::span<const Triangle> triangles,
                       std::uint32_t t, float u, float v) {
  const Triangle& tri = triangles[t];
  const TextureMaterial& material = a.uvs->materials[a.uvs->face_material[t]];
  if (!material.image) {
    const Color3f &c0 = a.vertex_colors[tri[0]], &c1 = a.vertex_colors[tri[1]],
                  &c2 = a.vertex_colors[tri[2]];
    return {interpolate(c0.r, c1.r, c2.r, u, v), interpolate(c0.g, c1.g, c2.g, u, v),
            interpolate(c0.b, c1.b, c2.b, u, v)};
  }
  const auto& uv = a.uvs->corner_uv[t];
  const TexCoord at{interpolate(uv[0].u, uv[1].u, uv[2].u, u, v),
                    interpolate(uv[0].v, uv[1].v, uv[2].v, u, v)};
  const TextureImage& image = a.images[*material.image];
  const Color3f texel = sample_linear(image.pixels, image.encoding, at);
  const float light = interpolate(a.light[tri[0]], a.light[tri[1]], a.light[tri[2]], u, v);
  const Color3f f = a.times_factor ? material.factor : Color3f{1, 1, 1};
  auto shown = [&](float linear, float factor) {
    return static_cast<float>(encode_channel(linear * factor * light, image.encoding)) / 255.0f;
  };
  return {shown(texel.r, f.r), shown(texel.g, f.g), shown(texel.b, f.b)};
}

}  // namespace countershade
