// VRML 2.0 for ZPrint: one Shape per part, each an IndexedFaceSet with per-vertex colours (ZPrint
// rejects per-face colour), coordinates as given (the pipeline passes millimetres).

#include <stdexcept>
#include <string>
#include <vector>

#include "engine/base/atomic_file.h"
#include "engine/io/detail/color_channels.h"
#include "engine/io/detail/mesh_writer_checks.h"
#include "engine/io/detail/text_output.h"
#include "engine/io/mesh_writer.h"

namespace countershade {
namespace {

using detail::TextOutput;
using detail::unit_channel;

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
    out << "        " << unit_channel(c.r) << " " << unit_channel(c.g) << " " << unit_channel(c.b)
        << ",\n";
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
      out << "        " << unit_channel(c.r) << " " << unit_channel(c.g) << " " << unit_channel(c.b)
          << ",\n";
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
  const MeshPart shape{.mesh = mesh, .colors = colors};
  write_vrml(path, std::span<const MeshPart>(&shape, 1));
}

void write_vrml(const std::filesystem::path& path, std::span<const MeshPart> shapes) {
  for (const MeshPart& shape : shapes)
    detail::check_writable(shape.mesh, shape.colors, true, "write_vrml");
  AtomicFile file(path);
  TextOutput out(file);
  out << "#VRML V2.0 utf8\n"
         "# Written by countershade: coordinates in millimetres, one colour per vertex.\n";
  for (const MeshPart& shape : shapes) write_shape(out, shape.mesh, shape.colors);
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
