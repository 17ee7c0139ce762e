#pragma once
// Hand-made textured scans with known answers: a bumpy square (a height field on a grid, UVs
// its x and y) with checkerboard textures, written as OBJ + MTL, PLY with texture_u/texture_v
// and comment TextureFile, glTF with external PNGs and GLB with the PNGs inside. Every format
// holds the same vertices, triangles and texture coordinates, so readers must agree.

#include <filesystem>
#include <string>
#include <vector>

#include "engine/base/image.h"
#include "engine/base/mesh.h"
#include "engine/base/textured_mesh.h"

namespace countershade::testing {

/// A size x size checkerboard of squares `square` texels wide, in colours a and b.
Image checkerboard(int size, int square, Rgb8 a, Rgb8 b);

/// mesh with a generated box atlas, for benchmarks on untextured scans (the bunny): each face
/// projected along the axis its normal is closest to, into tile (axis, sign) of a 3 x 2 grid
/// (inset by 2 %), and a texels x texels checkerboard image.
TexturedMesh box_atlas(TriangleMesh mesh, int texels);

struct TexturedFixture {
  TexturedMesh model;  // what every file holds (one image per material)
  /// The grid has cells x cells squares; materials 1 or 2 (the second for the right half).
  static TexturedFixture bumpy_square(int cells = 8, int materials = 1);

  /// Each writes the model and its images into folder and returns the main file.
  std::filesystem::path write_obj(const std::filesystem::path& folder) const;
  /// How a PLY stores texture coordinates: per vertex as texture_u/texture_v or s/t, or per
  /// face as a `texcoord` list of six floats.
  enum class PlyUv { texture_uv, st, face_texcoord };
  std::filesystem::path write_ply(const std::filesystem::path& folder,
                                  PlyUv uv = PlyUv::texture_uv) const;  // one material
  std::filesystem::path write_gltf(const std::filesystem::path& folder) const;
  std::filesystem::path write_glb(const std::filesystem::path& folder) const;

 private:
  void write_images(const std::filesystem::path& folder) const;
};

}  // namespace countershade::testing
