#pragma once
// Writing results: VRML 2.0 for ZPrint (IndexedFaceSet, per-vertex Color node, millimetres),
// binary PLY with uchar red/green/blue and optional named float fields per vertex, 3MF with the
// Materials and Properties extension's colours (today's colour printers), OBJ with per-vertex
// colours (a common interchange). Files are written to a temporary name beside the target and
// renamed when complete, so a failure never leaves a partial file. Vertex order is kept exactly
// as given. Every format writes the same colour numbers: [0, 1] floats, or their nearest 8-bit
// values where the format has bytes (PLY, 3MF).

#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "engine/base/mesh.h"
#include "engine/base/textured_mesh.h"

namespace countershade {

/// A per-vertex float array written as a PLY property of that name (e.g. "ao").
struct NamedField {
  std::string name;
  std::span<const float> values;  // one per vertex
};

/// VRML 2.0 with colorPerVertex TRUE. colors must have one entry per vertex.
void write_vrml(const std::filesystem::path& path, const TriangleMesh& mesh,
                std::span<const Color3f> colors);

/// One part of a file with several (a packed build: the printer reads them as one job).
struct MeshPart {
  const TriangleMesh& mesh;
  std::span<const Color3f> colors;  // one per vertex of mesh
};

/// Several Shapes in one VRML 2.0 file, each with its own per-vertex colours.
void write_vrml(const std::filesystem::path& path, std::span<const MeshPart> parts);

/// VRML 2.0 of a textured mesh, as ZPrint reads textured colour: one Shape per material that has
/// faces, with that material's vertices. A material with an image gets an ImageTexture whose
/// url is image_urls[image] (written beside the .wrl by the caller, before this), a
/// TextureCoordinate with one point per corner and a texCoordIndex; one without an image gets
/// per-vertex colours from `colors` (one per vertex of mesh.mesh). The images of `mesh` are not
/// read here.
void write_textured_vrml(const std::filesystem::path& path, const TexturedMesh& mesh,
                         std::span<const std::string> image_urls, std::span<const Color3f> colors);

/// Binary little-endian PLY. colors may be empty (no colour properties) or one per vertex.
/// comments: header lines `comment TEXT`, each one line.
void write_ply(const std::filesystem::path& path, const TriangleMesh& mesh,
               std::span<const Color3f> colors, std::span<const NamedField> fields = {},
               std::span<const std::string> comments = {});

/// 3MF in millimetres: one mesh object and one build item per part (no transform: the
/// coordinates are already placed), each triangle's corners coloured from its vertices'
/// colours, as the Materials and Properties extension's colorgroup with pid/p1/p2/p3 per
/// triangle. Written with lib3mf; throws IoError naming the lib3mf call that failed.
void write_3mf(const std::filesystem::path& path, std::span<const MeshPart> parts);
void write_3mf(const std::filesystem::path& path, const TriangleMesh& mesh,
               std::span<const Color3f> colors);

/// 3MF of a textured mesh, one object: a texture2d per image (PNG, inside the package, tiled
/// with wrap as our coordinates repeat), the triangles of a material with an image mapped with
/// a texture2dgroup (3MF's u, v have the same origin and direction as ours), the others
/// coloured per corner from `colors` (one per vertex of mesh.mesh).
void write_textured_3mf(const std::filesystem::path& path, const TexturedMesh& mesh,
                        std::span<const Color3f> colors);

/// Wavefront OBJ with the widely read colour extension `v x y z r g b` (floats in [0, 1]) and
/// 1-based `f a b c` faces; colors one per vertex.
void write_obj(const std::filesystem::path& path, const TriangleMesh& mesh,
               std::span<const Color3f> colors);

}  // namespace countershade
