#pragma once
// A scan whose colour is a texture (photogrammetry, structured light): the geometry as a
// TriangleMesh with shared vertices, and per corner of each triangle a texture coordinate, per
// triangle a material, per material an optional image. Texture coordinates follow OBJ and VRML:
// (0, 0) is the image's bottom-left corner, v grows upwards (glTF's top-down v is flipped when
// read). Coordinates outside [0, 1] repeat the image.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "engine/base/color.h"
#include "engine/base/image.h"
#include "engine/base/mesh.h"

namespace countershade {

struct TexCoord {
  float u = 0, v = 0;
  constexpr bool operator==(const TexCoord&) const = default;
};

/// How an image's 8-bit values encode light. Photos and textures are sRGB; a texture made by
/// a tool for linear data (rare for colour) would say so.
enum class ColorEncoding { srgb, linear };

/// One image as read from its file: 8-bit RGB, rows top to bottom (an alpha channel is
/// dropped: a print has no transparency).
struct TextureImage {
  std::string file;  // as the material named it (an embedded image: "embedded #N")
  Image pixels;
  ColorEncoding encoding = ColorEncoding::srgb;
};

/// A material: a colour factor (linear, multiplies the image, as glTF's baseColorFactor; the
/// whole colour when there is no image) and the image it samples, if any.
struct TextureMaterial {
  std::string name;
  Color3f factor{1.0f, 1.0f, 1.0f};
  std::optional<std::size_t> image;  // index into TexturedMesh::images
};

struct TexturedMesh {
  TriangleMesh mesh;  // positions welded where bit-identical; no vertex colours
  std::vector<std::array<TexCoord, 3>> corner_uv;  // one per triangle
  std::vector<std::uint32_t> face_material;        // one per triangle
  std::vector<TextureMaterial> materials;
  std::vector<TextureImage> images;

  bool has_texture() const { return !images.empty(); }
};

}  // namespace countershade
