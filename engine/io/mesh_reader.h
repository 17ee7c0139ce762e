#pragma once
// Reading scanned meshes: PLY (ascii, binary little/big endian, `face` lists and `tristrips`,
// per-vertex colours), OBJ, OFF, STL (ascii and binary, duplicate vertices welded), Draco and
// VRML 2.0 (IndexedFaceSets, their Transforms applied; what write_vrml writes reads back).
// Polygons are triangulated (fan). Units are the scanner's. glTF (.gltf) and GLB are recognised
// and probed here but read with their textures (engine/io/textured_reader.h). Every malformed input
// throws MeshFormatError naming the file and the line (text) or byte offset (binary); declared
// counts are checked against the file size before anything is allocated.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "engine/base/mesh.h"
#include "engine/base/run_control.h"

namespace countershade {

enum class MeshFormat { ply, obj, off, stl, drc, wrl, gltf, glb };

std::string_view format_name(MeshFormat format);
/// The format a file name's extension names (case-insensitive), if any.
std::optional<MeshFormat> format_from_extension(const std::filesystem::path& path);
/// The format recognised from a file's first bytes (magic numbers, keywords), if any.
std::optional<MeshFormat> sniff_format(std::span<const std::byte> head);

/// What a header says, without reading the body: enough to accept or refuse an upload.
struct MeshHeader {
  MeshFormat format;
  std::optional<std::uint64_t> vertex_count;  // when the header declares it
  std::optional<std::uint64_t> face_count;
  bool binary = false;
};
/// Recognises the format (content first, extension as a hint) and parses the header only.
/// Throws MeshFormatError when the file is not a mesh this engine reads.
MeshHeader probe_mesh(const std::filesystem::path& path);
/// The same for a file held in memory; source_name names it in errors and its extension is
/// the format hint.
MeshHeader probe_mesh(std::span<const std::byte> bytes, std::string_view source_name);

struct ReadStats {
  MeshFormat format;
  std::size_t polygons_read = 0;       // faces or strips as stored in the file
  std::size_t triangles_produced = 0;  // after triangulation, before preparation
  std::size_t vertices_welded = 0;     // STL: duplicates merged into shared vertices
  std::size_t faces_skipped = 0;       // faces with fewer than three corners (no area)
  bool had_colors = false;
};

struct ReadResult {
  TriangleMesh mesh;
  ReadStats stats;
};

/// Reads a mesh file. The format comes from the content, falling back to the extension.
/// Reports Stage::read progress and honours cancellation for large files.
ReadResult read_mesh(const std::filesystem::path& path, const RunControl& control = {});
/// Reads a mesh held in memory; source_name is used in error messages (fuzzing, uploads).
ReadResult read_mesh(std::span<const std::byte> bytes, MeshFormat format,
                     std::string_view source_name, const RunControl& control = {});

/// A per-vertex scalar property of a PLY file besides position and colour (e.g. "ao").
struct VertexFieldValues {
  std::string name;
  std::vector<float> values;  // one per vertex
};

/// Reads a PLY file and also returns its other scalar vertex properties, in file order: the
/// fields write_ply adds for inspection, or a scanner's "confidence". For tools and tests.
ReadResult read_ply_with_fields(const std::filesystem::path& path,
                                std::vector<VertexFieldValues>& fields,
                                const RunControl& control = {});

}  // namespace countershade
