#pragma once
// Writing results: VRML 2.0 for ZPrint (IndexedFaceSet, per-vertex Color node, millimetres),
// binary PLY with uchar red/green/blue and optional named float fields per vertex. Files are
// written to a temporary name beside the target and renamed when complete, so a failure never
// leaves a partial file. Vertex order is kept exactly as given.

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

/// One part of a VRML file with several (a packed build: ZPrint reads them as one job).
struct VrmlShape {
  const TriangleMesh& mesh;
  std::span<const Color3f> colors;  // one per vertex of mesh
};

/// Several Shapes in one VRML 2.0 file, each with its own per-vertex colours.
void write_vrml(const std::filesystem::path& path, std::span<const VrmlShape> shapes);

/// VRML 2.0 of a textured mesh, as ZPrint reads textured colour: one Shape per material that has
/// faces, with that material's vertices. A material with an image gets an ImageTexture whose
/// url is image_urls[image] (written beside the .wrl by the caller, before this), a
/// TextureCoordinate with one point per corner and a texCoordIndex; one without an image gets
/// per-vertex colours from `colors` (one per vertex of mesh.mesh). The images of `mesh` are not
/// read here.
void write_textured_vrml(const std::filesystem::path& path, const TexturedMesh& mesh,
                         std::span<const std::string> image_urls, std::span<const Color3f> colors);

/// Binary little-endian PLY. colors may be empty (no colour properties) or one per vertex.
void write_ply(const std::filesystem::path& path, const TriangleMesh& mesh,
               std::span<const Color3f> colors, std::span<const NamedField> fields = {});

}  // namespace countershade
