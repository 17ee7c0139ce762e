// Draco (.drc) through libdraco's decoder. Draco stores per-corner "points" that may split a
// position where normals or texture coordinates differ; vertices here are the position
// attribute's values, so those splits do not break connectivity.

#include <draco/compression/decode.h>

#include <limits>
#include <new>
#include <string>

#include "engine/errors.h"
#include "engine/mesh_parsers.h"

namespace countershade::detail {
namespace {

[[noreturn]] void fail(const ParseInput& input, const std::string& message) {
  throw MeshFormatError({std::string(input.name), std::nullopt, 0}, message);
}

/// Channel scale of an integer colour attribute the decoder does not normalise itself.
float colour_scale(const draco::PointAttribute& colour) {
  if (colour.normalized()) return 1.0f;
  switch (colour.data_type()) {
    case draco::DT_UINT8:
      return 1.0f / 255.0f;
    case draco::DT_UINT16:
      return 1.0f / 65535.0f;
    default:
      return 1.0f;
  }
}

std::vector<Color3f> read_colours(const ParseInput& input, const draco::Mesh& mesh,
                                  const draco::PointAttribute& position,
                                  const draco::PointAttribute& colour) {
  std::vector<Color3f> colours(position.size());
  const float scale = colour_scale(colour);
  for (draco::PointIndex p(0); p < mesh.num_points(); ++p) {
    float rgba[4] = {0, 0, 0, 1};
    if (!colour.ConvertValue<float>(colour.mapped_index(p),
                                    std::min<int>(colour.num_components(), 4), rgba)) {
      fail(input, "colour attribute cannot be converted");
    }
    const auto clamped = [scale](float v) { return std::clamp(v * scale, 0.0f, 1.0f); };
    const draco::AttributeValueIndex vertex = position.mapped_index(p);
    if (vertex.value() < colours.size()) {
      colours[vertex.value()] = {clamped(rgba[0]), clamped(rgba[1]), clamped(rgba[2])};
    }
  }
  return colours;
}

/// A buffer over the input whose header says it holds a triangle mesh.
void open_mesh_buffer(const ParseInput& input, draco::DecoderBuffer& buffer) {
  buffer.Init(reinterpret_cast<const char*>(input.bytes.data()), input.bytes.size());
  const auto type = draco::Decoder::GetEncodedGeometryType(&buffer);
  if (!type.ok()) fail(input, "not a Draco file: " + type.status().error_msg_string());
  if (type.value() != draco::TRIANGULAR_MESH) {
    fail(input, "Draco file holds a point cloud, not a triangle mesh");
  }
}

ReadResult decode(const ParseInput& input) {
  draco::DecoderBuffer buffer;
  open_mesh_buffer(input, buffer);
  draco::Decoder decoder;
  auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
  if (!decoded.ok()) fail(input, "Draco decoding failed: " + decoded.status().error_msg_string());
  const std::unique_ptr<draco::Mesh> mesh = std::move(decoded).value();
  if (!mesh) fail(input, "Draco decoding produced no mesh");

  const draco::PointAttribute* position =
      mesh->GetNamedAttribute(draco::GeometryAttribute::POSITION);
  if (!position || position->num_components() < 3) fail(input, "Draco mesh has no 3D positions");
  if (position->size() > std::numeric_limits<std::uint32_t>::max())
    fail(input, "too many vertices");

  ReadResult result{{}, {MeshFormat::drc}};
  TriangleMesh& out = result.mesh;
  ReadProgress progress(input.control, mesh->num_faces() + position->size());
  out.positions.resize(position->size());
  for (draco::AttributeValueIndex v(0); v < static_cast<std::uint32_t>(position->size()); ++v) {
    float xyz[3];
    if (!position->ConvertValue<float>(v, 3, xyz)) fail(input, "positions cannot be converted");
    const Vec3f p(xyz[0], xyz[1], xyz[2]);
    if (!is_finite(p))
      fail(input, "vertex " + std::to_string(v.value()) + " has a non-finite coordinate");
    out.positions[v.value()] = p;
  }
  out.triangles.reserve(mesh->num_faces());
  for (draco::FaceIndex f(0); f < mesh->num_faces(); ++f) {
    const draco::Mesh::Face& face = mesh->face(f);
    Triangle triangle;
    for (int corner = 0; corner < 3; ++corner) {
      if (face[corner].value() >= mesh->num_points()) fail(input, "face refers to a missing point");
      const std::uint32_t vertex = position->mapped_index(face[corner]).value();
      if (vertex >= out.positions.size()) fail(input, "face refers to a missing position");
      triangle[corner] = vertex;
    }
    out.triangles.push_back(triangle);
    if ((f.value() & 0xFFFF) == 0) progress.at(f.value());
  }
  if (out.triangles.empty()) fail(input, "Draco mesh has no faces");
  if (const auto* colour = mesh->GetNamedAttribute(draco::GeometryAttribute::COLOR)) {
    out.colors = read_colours(input, *mesh, *position, *colour);
  }
  result.stats.polygons_read = out.triangles.size();
  result.stats.triangles_produced = out.triangles.size();
  result.stats.had_colors = out.has_colors();
  progress.finish();
  return result;
}

}  // namespace

ReadResult read_drc(const ParseInput& input) {
  try {
    return decode(input);
  } catch (const std::bad_alloc&) {
    // A corrupt stream can make the decoder ask for absurd buffers.
    fail(input, "Draco data is corrupt (decoder ran out of memory)");
  } catch (const std::length_error&) {
    fail(input, "Draco data is corrupt (impossible sizes)");
  }
}

MeshHeader probe_drc(const ParseInput& input) {
  draco::DecoderBuffer buffer;
  open_mesh_buffer(input, buffer);
  return {MeshFormat::drc, std::nullopt, std::nullopt, true};
}

}  // namespace countershade::detail
