// Binary little-endian PLY: float x y z, uchar red green blue when colours are given, then one
// float property per named field; faces as uchar-count int vertex_indices. Records are packed
// into a large buffer and handed to the AtomicFile in pieces.

#include <bit>
#include <cstring>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/base/atomic_file.h"
#include "engine/io/detail/binary_cursor.h"
#include "engine/io/detail/color_channels.h"
#include "engine/io/detail/mesh_writer_checks.h"
#include "engine/io/mesh_writer.h"

namespace countershade {
namespace {

using detail::channel_byte;

/// Packs little-endian values into a block, flushing it to the file when nearly full.
class BinaryOutput {
 public:
  explicit BinaryOutput(AtomicFile& file) : file_(file) { bytes_.reserve(kBlockBytes); }

  template <typename T>
  void put(T value) {
    if constexpr (std::endian::native == std::endian::big) value = detail::byte_swapped(value);
    const std::size_t at = bytes_.size();
    bytes_.resize(at + sizeof(T));
    std::memcpy(bytes_.data() + at, &value, sizeof(T));
  }
  /// Call between records.
  void flush_if_full() {
    if (bytes_.size() >= kBlockBytes - kMaxRecordBytes) flush();
  }
  void flush() {
    file_.write(bytes_);
    bytes_.clear();
  }

 private:
  static constexpr std::size_t kBlockBytes = std::size_t{1} << 20;
  static constexpr std::size_t kMaxRecordBytes = std::size_t{64} << 10;

  AtomicFile& file_;
  std::vector<std::byte> bytes_;
};

void check_fields(const TriangleMesh& mesh, std::span<const NamedField> fields) {
  std::set<std::string> names = {"x", "y", "z", "red", "green", "blue"};
  for (const NamedField& field : fields) {
    const bool plain =
        !field.name.empty() && field.name.find_first_of(" \t\r\n") == std::string::npos;
    if (!plain) throw std::invalid_argument("write_ply: bad field name '" + field.name + "'");
    if (!names.insert(field.name).second) {
      throw std::invalid_argument("write_ply: duplicate property name '" + field.name + "'");
    }
    if (field.values.size() != mesh.vertex_count()) {
      throw std::invalid_argument("write_ply: field '" + field.name + "' has " +
                                  std::to_string(field.values.size()) + " values for " +
                                  std::to_string(mesh.vertex_count()) + " vertices");
    }
  }
  // Each field costs four bytes a vertex; keep a record well inside one output block.
  if (fields.size() > 1000) throw std::invalid_argument("write_ply: too many fields");
}

std::string header(const TriangleMesh& mesh, bool colors, std::span<const NamedField> fields,
                   std::span<const std::string> comments) {
  std::string text =
      "ply\n"
      "format binary_little_endian 1.0\n"
      "comment written by countershade\n";
  for (const std::string& comment : comments) {
    if (comment.find_first_of("\r\n") != std::string::npos)
      throw std::invalid_argument("write_ply: a comment holds a line break");
    text += "comment " + comment + "\n";
  }
  text += "element vertex " + std::to_string(mesh.vertex_count()) +
          "\n"
          "property float x\n"
          "property float y\n"
          "property float z\n";
  if (colors) text += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  for (const NamedField& field : fields) text += "property float " + field.name + "\n";
  text += "element face " + std::to_string(mesh.triangle_count()) +
          "\n"
          "property list uchar int vertex_indices\n"
          "end_header\n";
  return text;
}

}  // namespace

void write_ply(const std::filesystem::path& path, const TriangleMesh& mesh,
               std::span<const Color3f> colors, std::span<const NamedField> fields,
               std::span<const std::string> comments) {
  detail::check_writable(mesh, colors, false, "write_ply");
  check_fields(mesh, fields);
  const std::string head = header(mesh, !colors.empty(), fields, comments);
  AtomicFile file(path);
  file.write(head);
  BinaryOutput out(file);
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    const Vec3f& p = mesh.positions[v];
    out.put(p.x);
    out.put(p.y);
    out.put(p.z);
    if (!colors.empty()) {
      out.put(channel_byte(colors[v].r));
      out.put(channel_byte(colors[v].g));
      out.put(channel_byte(colors[v].b));
    }
    for (const NamedField& field : fields) out.put(field.values[v]);
    out.flush_if_full();
  }
  for (const Triangle& t : mesh.triangles) {
    out.put(std::uint8_t{3});
    for (std::uint32_t index : t) out.put(static_cast<std::int32_t>(index));
    out.flush_if_full();
  }
  out.flush();
  file.commit();
}

}  // namespace countershade
