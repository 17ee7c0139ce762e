// STL, binary and ascii. STL stores every triangle with its own three corners; corners with
// exactly equal coordinates are welded through a hash table into shared vertices, so the mesh
// has connectivity. A file is binary when its size is exactly 84 + 50 n for the n its header
// declares (binary files may start with "solid" too), or when it does not start with "solid".
#include "engine/io/detail/stl_reader.h"

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "engine/io/detail/binary_cursor.h"
#include "engine/io/detail/parse_input.h"
#include "engine/io/detail/text_scanner.h"

namespace countershade::detail {
namespace {

constexpr std::size_t kHeaderBytes = 84;
constexpr std::size_t kRecordBytes = 50;

/// Maps exactly equal positions to one vertex index: open addressing with linear probing over
/// a power-of-two table that doubles when half full.
class VertexWelder {
 public:
  VertexWelder(std::vector<Vec3f>& positions, std::size_t expected_vertices)
      : positions_(positions) {
    std::size_t capacity = 16;
    while (capacity < 2 * expected_vertices) capacity *= 2;
    slots_.assign(capacity, kEmpty);
  }

  std::uint32_t index_of(Vec3f p) {
    // +0.0f turns -0 into +0, so the two compare and hash alike.
    p = {p.x + 0.0f, p.y + 0.0f, p.z + 0.0f};
    std::size_t slot = hash(p) & (slots_.size() - 1);
    for (;;) {
      const std::uint32_t index = slots_[slot];
      if (index == kEmpty) break;
      if (positions_[index] == p) return index;
      slot = (slot + 1) & (slots_.size() - 1);
    }
    const auto index = static_cast<std::uint32_t>(positions_.size());
    positions_.push_back(p);
    slots_[slot] = index;
    if (2 * positions_.size() > slots_.size()) grow();
    return index;
  }

 private:
  static constexpr std::uint32_t kEmpty = std::numeric_limits<std::uint32_t>::max();

  static std::size_t hash(const Vec3f& p) {
    const std::uint64_t x = std::bit_cast<std::uint32_t>(p.x);
    const std::uint64_t y = std::bit_cast<std::uint32_t>(p.y);
    const std::uint64_t z = std::bit_cast<std::uint32_t>(p.z);
    std::uint64_t h =
        x * 0x9E3779B97F4A7C15ull ^ y * 0xC2B2AE3D27D4EB4Full ^ z * 0x165667B19E3779F9ull;
    h ^= h >> 29;
    return static_cast<std::size_t>(h);
  }

  void grow() {
    std::vector<std::uint32_t> old(slots_.size() * 2, kEmpty);
    old.swap(slots_);
    for (std::uint32_t index : old) {
      if (index == kEmpty) continue;
      std::size_t slot = hash(positions_[index]) & (slots_.size() - 1);
      while (slots_[slot] != kEmpty) slot = (slot + 1) & (slots_.size() - 1);
      slots_[slot] = index;
    }
  }

  std::vector<Vec3f>& positions_;
  std::vector<std::uint32_t> slots_;
};

/// Text STL is printable; binary data after the 80-byte header almost never is.
bool looks_textual(std::span<const std::byte> bytes) {
  for (std::byte b : bytes) {
    const auto c = static_cast<unsigned char>(b);
    if (c < 0x20 && c != '\n' && c != '\r' && c != '\t') return false;
    if (c == 0x7f) return false;
  }
  return true;
}

bool is_ascii_stl(std::span<const std::byte> bytes, std::uint64_t file_size) {
  const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  const std::size_t start = text.find_first_not_of(" \t\r\n");
  if (start == std::string_view::npos || !text.substr(start).starts_with("solid")) return false;
  if (bytes.size() >= kHeaderBytes) {
    const auto declared = load<std::uint32_t>(bytes.data() + 80, std::endian::little);
    if (file_size == kHeaderBytes + kRecordBytes * std::uint64_t{declared}) return false;
    const std::size_t probe_end = std::min(bytes.size(), kHeaderBytes + kRecordBytes);
    return looks_textual(bytes.subspan(80, probe_end - 80));
  }
  return true;
}

/// The triangle count of a binary STL, checked against the file size.
std::uint32_t binary_triangle_count(const ParseInput& input) {
  BinaryCursor cursor(input.bytes, input.name);
  if (input.bytes.size() < kHeaderBytes) {
    cursor.fail_at(0, "binary STL needs an 84-byte header, the file has " +
                          std::to_string(input.bytes.size()) + " bytes");
  }
  cursor.take(80, "header");
  const auto count = cursor.read<std::uint32_t>(std::endian::little, "triangle count");
  const std::uint64_t needed = kHeaderBytes + kRecordBytes * std::uint64_t{count};
  if (input.file_size < needed) {
    cursor.fail_at(80, "binary STL header declares " + std::to_string(count) + " triangles (" +
                           std::to_string(needed) + " bytes) but the file has " +
                           std::to_string(input.file_size) + " bytes (truncated)");
  }
  return count;
}

ReadResult read_binary(const ParseInput& input) {
  const std::uint32_t count = binary_triangle_count(input);
  ReadResult result{{}, {MeshFormat::stl}};
  TriangleMesh& mesh = result.mesh;
  ReadProgress progress(input.control, input.bytes.size());
  // A closed surface has about half as many vertices as triangles.
  mesh.triangles.reserve(count);
  mesh.positions.reserve(count / 2 + 3);
  VertexWelder welder(mesh.positions, count / 2 + 3);
  const std::byte* records = input.bytes.data() + kHeaderBytes;
  for (std::size_t t = 0; t < count; ++t) {
    const std::byte* record = records + t * kRecordBytes;
    Triangle triangle;
    for (int corner = 0; corner < 3; ++corner) {
      const std::byte* p = record + 12 + 12 * corner;
      const Vec3f position(load<float>(p, std::endian::little),
                           load<float>(p + 4, std::endian::little),
                           load<float>(p + 8, std::endian::little));
      if (!is_finite(position)) {
        throw MeshFormatError({std::string(input.name), std::nullopt,
                               static_cast<std::uint64_t>(p - input.bytes.data())},
                              "triangle " + std::to_string(t) + ": corner " +
                                  std::to_string(corner) + " has a non-finite coordinate");
      }
      triangle[corner] = welder.index_of(position);
    }
    mesh.triangles.push_back(triangle);
    if ((t & 0xFFF) == 0) progress.at(kHeaderBytes + t * kRecordBytes);
  }
  if (mesh.triangles.empty()) {
    throw MeshFormatError({std::string(input.name), std::nullopt, 80},
                          "binary STL declares no triangles");
  }
  mesh.positions.shrink_to_fit();
  result.stats.polygons_read = count;
  result.stats.triangles_produced = count;
  result.stats.vertices_welded = 3 * std::size_t{count} - mesh.positions.size();
  progress.finish();
  return result;
}

/// solid / facet normal / outer loop / vertex x y z (three or more) / endloop / endfacet /
/// endsolid, in any number of solids. Loops with more corners are fanned.
ReadResult read_ascii(const ParseInput& input) {
  ReadResult result{{}, {MeshFormat::stl}};
  TriangleMesh& mesh = result.mesh;
  TextScanner scan(input.text(), input.name);
  ReadProgress progress(input.control, input.bytes.size());
  // A facet takes well over 100 bytes of text.
  VertexWelder welder(mesh.positions, input.bytes.size() / 256);
  std::vector<std::uint32_t> loop;
  bool in_loop = false;
  std::size_t corners = 0;
  std::string_view line;
  while (scan.next_line(line)) {
    Tokens tokens(line);
    std::string_view keyword;
    if (!tokens.next(keyword)) continue;
    if (keyword == "vertex") {
      if (!in_loop) scan.fail("'vertex' outside 'outer loop'");
      float xyz[3];
      for (float& value : xyz) {
        std::string_view token;
        double parsed;
        if (!tokens.next(token) || !parse_real(token, parsed)) {
          scan.fail("vertex needs three numbers");
        }
        value = static_cast<float>(parsed);
        if (!std::isfinite(value))
          scan.fail("vertex coordinate " + quoted(token) + " is not a finite float");
      }
      loop.push_back(welder.index_of({xyz[0], xyz[1], xyz[2]}));
      ++corners;
    } else if (keyword == "outer") {
      if (in_loop) scan.fail("'outer loop' inside a loop");
      in_loop = true;
      loop.clear();
    } else if (keyword == "endloop") {
      if (!in_loop) scan.fail("'endloop' without 'outer loop'");
      if (loop.size() < 3) scan.fail("facet with fewer than three vertices");
      result.stats.triangles_produced += append_fan(mesh.triangles, loop);
      ++result.stats.polygons_read;
      in_loop = false;
    } else if (keyword != "solid" && keyword != "endsolid" && keyword != "facet" &&
               keyword != "endfacet") {
      scan.fail("unexpected " + quoted(keyword) + " in ascii STL");
    }
    progress.at(scan.offset());
  }
  if (in_loop) scan.fail("file ends inside a facet (truncated)");
  if (mesh.triangles.empty()) scan.fail("ascii STL without facets");
  mesh.positions.shrink_to_fit();
  result.stats.vertices_welded = corners - mesh.positions.size();
  progress.finish();
  return result;
}

}  // namespace

ReadResult read_stl(const ParseInput& input) {
  return is_ascii_stl(input.bytes, input.file_size) ? read_ascii(input) : read_binary(input);
}

MeshHeader probe_stl(const ParseInput& input) {
  if (is_ascii_stl(input.bytes, input.file_size)) {
    return {MeshFormat::stl, std::nullopt, std::nullopt, false};
  }
  return {MeshFormat::stl, std::nullopt, binary_triangle_count(input), true};
}

}  // namespace countershade::detail
