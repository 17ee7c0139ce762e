#pragma once
// Helpers for the I/O tests: a scratch directory, files written byte for byte, independent
// encoders that turn a mesh into each input format (so that readers are checked against text
// written here, not against our own writers), and checks for located MeshFormatErrors.

#include <gtest/gtest.h>
#include <stdlib.h>

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include "engine/base/errors.h"
#include "engine/base/mesh.h"
#include "engine/io/mesh_reader.h"

namespace countershade::testing {

/// A fresh directory under the system temp dir, removed with everything in it.
class ScratchDir {
 public:
  ScratchDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "io-test-XXXXXX").string();
    if (!::mkdtemp(pattern.data())) throw std::runtime_error("mkdtemp failed");
    path_ = pattern;
  }
  ~ScratchDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }
  /// Names of the entries in the directory, hidden ones included.
  std::vector<std::string> entries() const {
    std::vector<std::string> names;
    for (const auto& entry : std::filesystem::directory_iterator(path_)) {
      names.push_back(entry.path().filename().string());
    }
    return names;
  }

 private:
  std::filesystem::path path_;
};

inline void write_bytes(const std::filesystem::path& path, std::string_view bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(out.good()) << path;
}

inline std::string read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline std::span<const std::byte> bytes_of(std::string_view text) {
  return std::as_bytes(std::span(text.data(), text.size()));
}

/// Reads a mesh held in a string through the in-memory path.
inline ReadResult read_text(std::string_view data, MeshFormat format,
                            std::string_view name = "test") {
  return read_mesh(bytes_of(data), format, name);
}

/// Shortest text that reads back to exactly the same float.
inline std::string number(float value) {
  char digits[32];
  const auto [end, ec] = std::to_chars(digits, digits + sizeof digits, value);
  return std::string(digits, end);
}

/// Appends a value's bytes in the given byte order.
template <typename T>
void append(std::string& out, T value, std::endian order = std::endian::little) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  if (order != std::endian::native) std::reverse(raw, raw + sizeof(T));
  out.append(raw, sizeof(T));
}

/// The mesh with a distinct, 8-bit exact colour on every vertex.
inline TriangleMesh with_colors(TriangleMesh mesh) {
  mesh.colors.clear();
  for (std::size_t i = 0; i < mesh.vertex_count(); ++i) {
    mesh.colors.push_back({static_cast<float>(i % 256) / 255.0f,
                           static_cast<float>((i * 7) % 256) / 255.0f,
                           static_cast<float>((i * 13) % 256) / 255.0f});
  }
  return mesh;
}

inline std::string ply_header(const TriangleMesh& mesh, std::string_view format, bool colors) {
  std::string text = "ply\nformat " + std::string(format) + " 1.0\ncomment test\n";
  text += "element vertex " + std::to_string(mesh.vertex_count()) + "\n";
  text += "property float x\nproperty float y\nproperty float z\n";
  if (colors) text += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  text += "element face " + std::to_string(mesh.triangle_count()) + "\n";
  text += "property list uchar int vertex_indices\nend_header\n";
  return text;
}

inline std::uint8_t byte_of(float channel) {
  return static_cast<std::uint8_t>(std::lround(channel * 255.0f));
}

/// "x y z" and, when the mesh has colours, " r g b" as 0-255 integers, then `tail`.
inline std::string vertex_line(const TriangleMesh& mesh, std::size_t i,
                               std::string_view tail = "") {
  const Vec3f& p = mesh.positions[i];
  std::string text = number(p.x) + " " + number(p.y) + " " + number(p.z);
  if (mesh.has_colors()) {
    const Color3f& c = mesh.colors[i];
    text += " " + std::to_string(byte_of(c.r)) + " " + std::to_string(byte_of(c.g)) + " " +
            std::to_string(byte_of(c.b)) + std::string(tail);
  }
  return text + "\n";
}

inline std::string to_ascii_ply(const TriangleMesh& mesh) {
  std::string text = ply_header(mesh, "ascii", mesh.has_colors());
  for (std::size_t i = 0; i < mesh.vertex_count(); ++i) text += vertex_line(mesh, i);
  for (const Triangle& t : mesh.triangles) {
    text += "3 " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " + std::to_string(t[2]) +
            "\n";
  }
  return text;
}

inline std::string to_binary_ply(const TriangleMesh& mesh, std::endian order) {
  std::string out =
      ply_header(mesh, order == std::endian::little ? "binary_little_endian" : "binary_big_endian",
                 mesh.has_colors());
  for (std::size_t i = 0; i < mesh.vertex_count(); ++i) {
    const Vec3f& p = mesh.positions[i];
    append(out, p.x, order);
    append(out, p.y, order);
    append(out, p.z, order);
    if (mesh.has_colors()) {
      const Color3f& c = mesh.colors[i];
      append(out, byte_of(c.r), order);
      append(out, byte_of(c.g), order);
      append(out, byte_of(c.b), order);
    }
  }
  for (const Triangle& t : mesh.triangles) {
    append(out, std::uint8_t{3}, order);
    for (std::uint32_t v : t) append(out, static_cast<std::int32_t>(v), order);
  }
  return out;
}

/// How many lines of an OBJ are `v` with six numbers (position and colour), as write_obj
/// writes one per vertex.
inline std::size_t coloured_obj_vertices(const std::string& obj) {
  std::istringstream lines(obj);
  std::size_t count = 0;
  for (std::string line; std::getline(lines, line);) {
    std::istringstream in(line);
    std::string kind;
    in >> kind;
    int numbers = 0;
    for (double value = 0; in >> value;) ++numbers;
    if (kind == "v" && numbers == 6) ++count;
  }
  return count;
}

inline std::string to_obj(const TriangleMesh& mesh) {
  std::string text = "# test mesh\no test\n";
  for (std::size_t i = 0; i < mesh.vertex_count(); ++i) {
    const Vec3f& p = mesh.positions[i];
    text += "v " + number(p.x) + " " + number(p.y) + " " + number(p.z);
    if (mesh.has_colors()) {
      const Color3f& c = mesh.colors[i];
      text += " " + number(c.r) + " " + number(c.g) + " " + number(c.b);
    }
    text += "\n";
  }
  for (const Triangle& t : mesh.triangles) {
    text += "f " + std::to_string(t[0] + 1) + " " + std::to_string(t[1] + 1) + " " +
            std::to_string(t[2] + 1) + "\n";
  }
  return text;
}

inline std::string to_off(const TriangleMesh& mesh) {
  std::string text = mesh.has_colors() ? "COFF\n" : "OFF\n";
  text += "# a comment line\n";
  text +=
      std::to_string(mesh.vertex_count()) + " " + std::to_string(mesh.triangle_count()) + " 0\n";
  for (std::size_t i = 0; i < mesh.vertex_count(); ++i) text += vertex_line(mesh, i, " 255");
  for (const Triangle& t : mesh.triangles) {
    text += "3 " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " + std::to_string(t[2]) +
            "\n";
  }
  return text;
}

inline std::string to_ascii_stl(const TriangleMesh& mesh) {
  std::string text = "solid test\n";
  for (const Triangle& t : mesh.triangles) {
    text += "  facet normal 0 0 1\n    outer loop\n";
    for (std::uint32_t v : t) {
      const Vec3f& p = mesh.positions[v];
      text += "      vertex " + number(p.x) + " " + number(p.y) + " " + number(p.z) + "\n";
    }
    text += "    endloop\n  endfacet\n";
  }
  return text + "endsolid test\n";
}

/// Binary STL; `header` fills the 80-byte header (e.g. "solid ..." as some exporters write).
inline std::string to_binary_stl(const TriangleMesh& mesh, std::string header = "binary test") {
  header.resize(80, ' ');
  std::string out = header;
  append(out, static_cast<std::uint32_t>(mesh.triangle_count()));
  for (const Triangle& t : mesh.triangles) {
    for (int i = 0; i < 3; ++i) append(out, 0.0f);
    for (std::uint32_t v : t) {
      append(out, mesh.positions[v].x);
      append(out, mesh.positions[v].y);
      append(out, mesh.positions[v].z);
    }
    append(out, std::uint16_t{0});
  }
  return out;
}

inline void expect_same_mesh(const TriangleMesh& actual, const TriangleMesh& expected,
                             bool compare_colors = true) {
  ASSERT_EQ(actual.vertex_count(), expected.vertex_count());
  ASSERT_EQ(actual.triangle_count(), expected.triangle_count());
  for (std::size_t i = 0; i < expected.vertex_count(); ++i) {
    ASSERT_EQ(actual.positions[i], expected.positions[i]) << "vertex " << i;
  }
  for (std::size_t i = 0; i < expected.triangle_count(); ++i) {
    ASSERT_EQ(actual.triangles[i], expected.triangles[i]) << "triangle " << i;
  }
  if (!compare_colors) return;
  ASSERT_EQ(actual.has_colors(), expected.has_colors());
  for (std::size_t i = 0; i < expected.colors.size(); ++i) {
    ASSERT_NEAR(actual.colors[i].r, expected.colors[i].r, 0.501f / 255) << "colour " << i;
    ASSERT_NEAR(actual.colors[i].g, expected.colors[i].g, 0.501f / 255) << "colour " << i;
    ASSERT_NEAR(actual.colors[i].b, expected.colors[i].b, 0.501f / 255) << "colour " << i;
  }
}

/// Runs `read` and expects a MeshFormatError whose message contains `fragment`.
inline MeshFormatError expect_format_error(const std::function<void()>& read,
                                           std::string_view fragment) {
  try {
    read();
  } catch (const MeshFormatError& error) {
    EXPECT_NE(std::string(error.what()).find(fragment), std::string::npos)
        << "message: " << error.what() << "\nexpected to contain: " << fragment;
    return error;
  }
  ADD_FAILURE() << "no MeshFormatError (expected one containing '" << fragment << "')";
  return MeshFormatError({}, "none");
}

}  // namespace countershade::testing
