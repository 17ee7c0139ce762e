// VRML 2.0 for ZPrint: one Shape per part, each an IndexedFaceSet with per-vertex colours (ZPrint
// rejects per-face colour), coordinates as given (the pipeline passes millimetres). Numbers are
// formatted with std::to_chars (shortest form that reads back exactly) into a large buffer
// that is handed to the AtomicFile in pieces.

#include <algorithm>
#include <charconv>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/base/atomic_file.h"
#include "engine/io/detail/mesh_writer_checks.h"
#include "engine/io/mesh_writer.h"

namespace countershade {
namespace {

/// Text assembled in a fixed-size block and flushed to the file when nearly full.
class TextOutput {
 public:
  explicit TextOutput(AtomicFile& file) : file_(file) { text_.reserve(kBlockBytes + kSlack); }

  TextOutput& operator<<(std::string_view text) {
    text_ += text;
    flush_if_full();
    return *this;
  }
  TextOutput& operator<<(float value) { return number(value); }
  TextOutput& operator<<(std::uint32_t value) { return number(value); }

  void flush() {
    file_.write(text_);
    text_.clear();
  }

 private:
  static constexpr std::size_t kBlockBytes = std::size_t{1} << 20;
  static constexpr std::size_t kSlack = 64;

  template <typename T>
  TextOutput& number(T value) {
    char digits[32];
    const auto [end, ec] = std::to_chars(digits, digits + sizeof digits, value);
    text_.append(digits, static_cast<std::size_t>(end - digits));
    flush_if_full();
    return *this;
  }
  void flush_if_full() {
    if (text_.size() >= kBlockBytes) flush();
  }

  AtomicFile& file_;
  std::string text_;
};

/// A colour channel as VRML wants it, in [0, 1] (NaN becomes 0).
float unit(float channel) {
  return channel >= 0.0f ? std::min(channel, 1.0f) : 0.0f;
}

// One Shape: an IndexedFaceSet with its own per-vertex colours.
void write_shape(TextOutput& out, const TriangleMesh& mesh, std::span<const Color3f> colors) {
  out << "Shape {\n"
         "  appearance Appearance { material Material { } }\n"
         "  geometry IndexedFaceSet {\n"
         "    solid TRUE\n"
         "    colorPerVertex TRUE\n"
         "    coord Coordinate {\n"
         "      point [\n";
  for (const Vec3f& p : mesh.positions) {
    out << "        " << p.x << " " << p.y << " " << p.z << ",\n";
  }
  out << "      ]\n"
         "    }\n"
         "    color Color {\n"
         "      color [\n";
  for (const Color3f& c : colors) {
    out << "        " << unit(c.r) << " " << unit(c.g) << " " << unit(c.b) << ",\n";
  }
  out << "      ]\n"
         "    }\n"
         "    coordIndex [\n";
  for (const Triangle& t : mesh.triangles) {
    out << "      " << t[0] << ", " << t[1] << ", " << t[2] << ", -1,\n";
  }
  out << "    ]\n"
         "  }\n"
         "}\n";
}

/// A VRML string literal: quotes and backslashes escaped.
std::string quoted_url(const std::string& url) {
  std::string text = "\"";
  for (char c : url) {
    if (c == '"' || c == '\\') text += '\\';
    text += c;
  }
  return text + "\"";
}

/// One material's Shape: its faces, the vertices they use (renumbered), and either the
/// texture with per-corner coordinates or per-vertex colours.
void write_material_shape(TextOutput& out, const TexturedMesh& m, std::uint32_t material,
                          const std::string* url, std::span<const Color3f> colors) {
  std::vector<std::uint32_t> faces;
  for (std::size_t t = 0; t < m.mesh.triangle_count(); ++t)
    if (m.face_material[t] == material) faces.push_back(static_cast<std::uint32_t>(t));
  if (faces.empty()) return;
  constexpr std::uint32_t kUnused = ~std::uint32_t{0};
  std::vector<std::uint32_t> local(m.mesh.vertex_count(), kUnused);
  std::vector<std::uint32_t> used;
  for (std::uint32_t t : faces)
    for (std::uint32_t v : m.mesh.triangles[t])
      if (local[v] == kUnused) {
        local[v] = static_cast<std::uint32_t>(used.size());
        used.push_back(v);
      }
  out << "Shape {\n  appearance Appearance {\n    material Material { }\n";
  if (url) out << "    texture ImageTexture { url " << quoted_url(*url) << " }\n";
  out << "  }\n"
         "  geometry IndexedFaceSet {\n"
         "    solid TRUE\n";
  if (!url) out << "    colorPerVertex TRUE\n";
  out << "    coord Coordinate {\n      point [\n";
  for (std::uint32_t v : used) {
    const Vec3f& p = m.mesh.positions[v];
    out << "        " << p.x << " " << p.y << " " << p.z << ",\n";
  }
  out << "      ]\n    }\n";
  if (url) {
    out << "    texCoord TextureCoordinate {\n      point [\n";
    for (std::uint32_t t : faces)
      for (const TexCoord& uv : m.corner_uv[t]) out << "        " << uv.u << " " << uv.v << ",\n";
    out << "      ]\n    }\n";
  } else {
    out << "    color Color {\n      color [\n";
    for (std::uint32_t v : used) {
      const Color3f& c = colors[v];
      out << "        " << unit(c.r) << " " << unit(c.g) << " " << unit(c.b) << ",\n";
    }
    out << "      ]\n    }\n";
  }
  out << "    coordIndex [\n";
  for (std::uint32_t t : faces) {
    const Triangle& tri = m.mesh.triangles[t];
    out << "      " << local[tri[0]] << ", " << local[tri[1]] << ", " << local[tri[2]] << ", -1,\n";
  }
  out << "    ]\n";
  if (url) {
    out << "    texCoordIndex [\n";
    for (std::uint32_t k = 0; k < faces.size(); ++k)
      out << "      " << 3 * k << ", " << 3 * k + 1 << ", " << 3 * k + 2 << ", -1,\n";
    out << "    ]\n";
  }
  out << "  }\n}\n";
}

}  // namespace

void write_vrml(const std::filesystem::path& path, const TriangleMesh& mesh,
                std::span<const Color3f> colors) {
  const VrmlShape shape{.mesh = mesh, .colors = colors};
  write_vrml(path, std::span<const VrmlShape>(&shape, 1));
}

void write_vrml(const std::filesystem::path& path, std::span<const VrmlShape> shapes) {
  for (const VrmlShape& shape : shapes)
    detail::check_writable(shape.mesh, shape.colors, true, "write_vrml");
  AtomicFile file(path);
  TextOutput out(file);
  out << "#VRML V2.0 utf8\n"
         "# Written by countershade: coordinates in millimetres, one colour per vertex.\n";
  for (const VrmlShape& shape : shapes) write_shape(out, shape.mesh, shape.colors);
  out.flush();
  file.commit();
}

void write_textured_vrml(const std::filesystem::path& path, const TexturedMesh& mesh,
                         std::span<const std::string> image_urls, std::span<const Color3f> colors) {
  detail::check_writable(mesh.mesh, colors, true, "write_textured_vrml");
  if (mesh.corner_uv.size() != mesh.mesh.triangle_count() ||
      mesh.face_material.size() != mesh.mesh.triangle_count())
    throw std::invalid_argument("write_textured_vrml: texture coordinates or materials missing");
  for (const TextureMaterial& material : mesh.materials)
    if (material.image && *material.image >= image_urls.size())
      throw std::invalid_argument("write_textured_vrml: no url for image " +
                                  std::to_string(*material.image));
  AtomicFile file(path);
  TextOutput out(file);
  out << "#VRML V2.0 utf8\n"
         "# Written by countershade: coordinates in millimetres, colour from textures.\n";
  for (std::uint32_t m = 0; m < mesh.materials.size(); ++m) {
    const auto& image = mesh.materials[m].image;
    write_material_shape(out, mesh, m, image ? &image_urls[*image] : nullptr, colors);
  }
  out.flush();
  file.commit();
}

}  // namespace countershade
