// Draco (.drc) through libdraco's decoder. Draco stores per-corner "points" that may split a
// position where normals or texture coordinates differ; vertices here are the position
// attribute's values, so those splits do not break connectivity.
#include "engine/io/detail/draco_reader.h"

#include <draco/compression/decode.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <new>
#include <span>
#include <string>
#include <vector>

#include "engine/base/errors.h"
#include "engine/io/detail/parse_input.h"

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
  // Colours are unsigned integers or floats. libdraco converts a DT_BOOL attribute by loading
  // its bytes as bool, undefined for any byte but 0 and 1 (found by tests/fuzz/fuzz_drc), and
  // signed or 64-bit colours are no colour format in use: refused before any conversion.
  switch (colour.data_type()) {
    case draco::DT_UINT8:
    case draco::DT_UINT16:
    case draco::DT_UINT32:
    case draco::DT_FLOAT32:
      break;
    default:
      fail(input, "colour attribute has data type " +
                      std::to_string(static_cast<int>(colour.data_type())) +
                      " (expected 8, 16 or 32-bit unsigned integers or 32-bit floats)");
  }
  std::vector<Color3f> colours(position.size());
  const float scale = colour_scale(colour);
  for (draco::PointIndex p(0); p < mesh.num_points(); ++p) {
    float rgba[4] = {0, 0, 0, 1};
    if (!colour.ConvertValue<float>(
            colour.mapped_index(p),
            static_cast<std::int8_t>(std::min<int>(colour.num_components(), 4)), rgba)) {
      fail(input, "colour attribute cannot be converted");
    }
    // A NaN would pass through std::clamp (found by tests/fuzz/fuzz_drc); PLY refuses them too.
    for (int c = 0; c < 3; ++c) {
      if (!std::isfinite(rgba[c] * scale)) {
        fail(input, "point " + std::to_string(p.value()) + " has a non-finite colour");
      }
    }
    const auto clamped = [scale](float v) { return std::clamp(v * scale, 0.0f, 1.0f); };
    const draco::AttributeValueIndex vertex = position.mapped_index(p);
    if (vertex.value() < colours.size()) {
      colours[vertex.value()] = {clamped(rgba[0]), clamped(rgba[1]), clamped(rgba[2])};
    }
  }
  return colours;
}

// libdraco trusts the counts a stream declares: 74 bytes declaring ~30 M edgebreaker faces made
// it allocate 400 MB and spend half a minute before failing, a metadata entry's declared size is
// allocated before it is read, and nested metadata is decoded by recursion (all found by
// tests/fuzz/fuzz_drc). So the header is walked here first, the way libdraco 1.5 reads it
// (draco/compression/point_cloud/point_cloud_decoder.cc, mesh_edgebreaker_decoder_impl.cc,
// metadata/metadata_decoder.cc), and declared sizes are checked against the bytes there are.

/// Draco's best case, a flat regular grid, stores about 17 faces per byte (draco_encoder -cl 10
/// on a 400 x 400 grid); 256 leaves a wide margin, plus a floor for tiny files.
constexpr std::uint64_t kMaxFacesPerByte = 256;
constexpr std::uint64_t kMinFaceAllowance = 4096;
constexpr std::size_t kMaxMetadataDepth = 32;

/// Reads the little-endian and variable-length fields of a Draco header; every read is bounded.
class DracoFields {
 public:
  explicit DracoFields(std::span<const std::byte> bytes) : bytes_(bytes) {}
  std::size_t remaining() const { return bytes_.size() - pos_; }
  bool skip(std::uint64_t n) {
    if (n > remaining()) return false;
    pos_ += static_cast<std::size_t>(n);
    return true;
  }
  bool u8(std::uint8_t& value) {
    if (remaining() < 1) return false;
    value = static_cast<std::uint8_t>(bytes_[pos_++]);
    return true;
  }
  bool u16(std::uint16_t& value) {
    std::uint8_t lo, hi;
    if (!u8(lo) || !u8(hi)) return false;
    value = static_cast<std::uint16_t>(lo | hi << 8);
    return true;
  }
  bool u32(std::uint64_t& value) {
    value = 0;
    for (int shift = 0; shift < 32; shift += 8) {
      std::uint8_t byte;
      if (!u8(byte)) return false;
      value |= std::uint64_t{byte} << shift;
    }
    return true;
  }
  /// LEB128, at most 5 bytes for a 32-bit value.
  bool varint(std::uint64_t& value) {
    value = 0;
    for (int shift = 0; shift < 35; shift += 7) {
      std::uint8_t byte;
      if (!u8(byte)) return false;
      value |= std::uint64_t{byte & 0x7fu} << shift;
      if (!(byte & 0x80)) return true;
    }
    return false;
  }

 private:
  std::span<const std::byte> bytes_;
  std::size_t pos_ = 0;
};

/// Walks one metadata element and its sub-elements (iteratively: depth is bounded here).
void check_metadata_element(const ParseInput& input, DracoFields& fields) {
  const auto name = [&] {
    std::uint8_t length;
    return fields.u8(length) && fields.skip(length);
  };
  std::vector<std::uint64_t> subs_left;  // per open level
  for (;;) {
    std::uint64_t entries, subs;
    if (!fields.varint(entries)) return;  // truncated: libdraco reports it
    for (std::uint64_t i = 0; i < entries; ++i) {
      std::uint64_t size;
      if (!name() || !fields.varint(size)) return;
      if (size > fields.remaining()) {
        fail(input, "Draco metadata entry declares " + std::to_string(size) +
                        " bytes, more than the file holds (corrupt file)");
      }
      fields.skip(size);
    }
    if (!fields.varint(subs)) return;
    subs_left.push_back(subs);
    if (subs_left.size() > kMaxMetadataDepth) {
      fail(input, "Draco metadata nested deeper than " + std::to_string(kMaxMetadataDepth) +
                      " levels (corrupt file)");
    }
    while (!subs_left.empty() && subs_left.back() == 0) subs_left.pop_back();
    if (subs_left.empty()) return;
    --subs_left.back();
    if (!name()) return;
  }
}

/// Refuses a stream whose declared sizes its bytes cannot hold, before libdraco allocates for
/// them. Streams this walk cannot follow (truncated, other encodings) are left to libdraco,
/// whose sequential decoder checks its own counts against the buffer.
void check_declared_sizes(const ParseInput& input) {
  DracoFields fields(input.bytes);
  std::uint8_t major, minor, type, method;
  std::uint16_t flags;
  if (!fields.skip(5) || !fields.u8(major) || !fields.u8(minor) || !fields.u8(type) ||
      !fields.u8(method) || !fields.u16(flags)) {
    return;
  }
  const int version = major << 8 | minor;
  if (version >= 0x0103 && (flags & 0x8000)) {
    std::uint64_t attributes;
    if (!fields.varint(attributes)) return;
    for (std::uint64_t i = 0; i <= attributes; ++i) {  // each attribute's, then the file's
      std::uint64_t id;
      if (i < attributes && !fields.varint(id)) return;
      check_metadata_element(input, fields);
    }
  }
  if (type != draco::TRIANGULAR_MESH || method != draco::MESH_EDGEBREAKER_ENCODING) return;
  // Before bitstream 2.0 counts are raw uint32, since then varints; 2.2 dropped num_new_vertices.
  const auto count = [&](std::uint64_t& value) {
    return version < 0x0200 ? fields.u32(value) : fields.varint(value);
  };
  std::uint8_t traversal;
  std::uint64_t new_vertices = 0, vertices, faces;
  if (!fields.u8(traversal) || (version < 0x0202 && !count(new_vertices)) || !count(vertices) ||
      !count(faces)) {
    return;
  }
  std::uint8_t attribute_data;
  std::uint64_t symbols = 0, split_symbols = 0;
  if (fields.u8(attribute_data) && count(symbols)) count(split_symbols);
  const std::uint64_t allowed = kMaxFacesPerByte * input.bytes.size() + kMinFaceAllowance;
  if (faces > allowed || vertices + split_symbols > allowed) {
    fail(input, "Draco header declares " + std::to_string(faces) + " faces and " +
                    std::to_string(vertices + split_symbols) + " vertices, more than " +
                    std::to_string(input.bytes.size()) +
                    " bytes can encode (corrupt file or header)");
  }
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
  check_declared_sizes(input);
  draco::Decoder decoder;
  auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
  if (!decoded.ok()) fail(input, "Draco decoding failed: " + decoded.status().error_msg_string());
  const std::unique_ptr<draco::Mesh> mesh = std::move(decoded).value();
  if (!mesh) fail(input, "Draco decoding produced no mesh");

  const draco::PointAttribute* position =
      mesh->GetNamedAttribute(draco::GeometryAttribute::POSITION);
  if (!position || position->num_components() < 3) fail(input, "Draco mesh has no 3D positions");
  // As for colours: libdraco converts DT_BOOL by loading bytes as bool, undefined for any byte
  // but 0 and 1 (found by tests/fuzz/fuzz_drc), and boolean coordinates are no mesh anyway.
  if (position->data_type() == draco::DT_BOOL || position->data_type() == draco::DT_INVALID ||
      position->data_type() >= draco::DT_TYPES_COUNT) {
    fail(input, "position attribute has data type " +
                    std::to_string(static_cast<int>(position->data_type())) +
                    " (expected integers or floats)");
  }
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
