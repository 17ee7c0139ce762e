#pragma once
// The texture part of a textured job's preview inputs (engine/preview/preview_inputs.h), in one
// binary file beside their PLY, written atomically: per triangle its material and its corners'
// texture coordinates (exact floats), the materials, and each image twice as PNG, the scan's
// and the counter-shaded (lossless, and the smallest exact form of 8-bit images).
//
// Layout, little-endian: the 29 bytes "countershade preview texture\n", u32 version (1),
// u64 vertices, u64 triangles (of the mesh it belongs to); u32 materials, each f32 r g b,
// i64 image (-1: none), u32 length + name; u32 images, each u8 encoding (0 sRGB, 1 linear),
// u32 length + file name, u64 length + scan PNG, u64 length + counter-shaded PNG; per triangle
// u32 material; per triangle six f32 (u0 v0 u1 v1 u2 v2).

#include <cstddef>
#include <filesystem>
#include <span>
#include <vector>

#include "engine/base/textured_mesh.h"

namespace countershade {

struct PreviewTexture {
  /// corner_uv, face_material, materials and the counter-shaded images; mesh left empty (the
  /// PLY holds it).
  TexturedMesh shaded;
  std::vector<TextureImage> scan_images;  // one per shaded.images, as the scan had them
};

/// Writes shaded's texture coordinates, materials and images, with scan_images (one per image
/// of shaded, the same sizes). IoError when the file cannot be written.
void write_preview_texture(const std::filesystem::path& path, const TexturedMesh& shaded,
                           std::span<const TextureImage> scan_images);

/// Reads one back. IoError when it cannot be opened; MeshFormatError naming the file and the
/// byte offset for one that is truncated, not such a file, or of another mesh than one of
/// `vertices` and `triangles`.
PreviewTexture read_preview_texture(const std::filesystem::path& path, std::size_t vertices,
                                    std::size_t triangles);

}  // namespace countershade
