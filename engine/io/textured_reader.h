#pragma once
// Reading textured scans: OBJ with its MTL files and images (map_Kd, several materials,
// usemtl), glTF 2.0 and GLB (baseColorTexture and baseColorFactor, TEXCOORD_0; images external,
// in the .bin or in data URIs) and PLY with per-vertex texture_u/texture_v or s/t, or per-face
// texcoord, and `comment TextureFile`. Files are parsed by assimp (Debian's libassimp, which
// reads all three, so one packaged parser serves every textured format); images are decoded
// by engine/io/image_reader.h. Images are looked up beside the file that names them
// (backslashes read as folder separators, as Windows exporters write them).
//
// Untextured OBJ and PLY keep the engine's own readers (engine/io/mesh_reader.h):
// has_texture_references decides which path a file takes.

#include <filesystem>
#include <string>

#include "engine/base/run_control.h"
#include "engine/base/textured_mesh.h"

namespace countershade {

/// True for .gltf and .glb, for an OBJ with `mtllib` and `vt` lines whose MTL names a map_Kd,
/// and for a PLY whose header declares texture coordinates and a `comment TextureFile`.
/// Reads at most the OBJ text and its MTLs, or the PLY's header.
bool has_texture_references(const std::filesystem::path& path);

struct TexturedRead {
  TexturedMesh textured;
  std::string format;  // "obj", "ply", "gltf" or "glb"
  std::size_t polygons_read = 0;
};

/// Reads a textured scan and every image it names. Throws MeshFormatError naming the file
/// when assimp cannot parse it, and TextureImageError naming the image and the file, line
/// and field that referred to it when an image is missing or cannot be decoded.
TexturedRead read_textured_mesh(const std::filesystem::path& path, const RunControl& control = {});

}  // namespace countershade
