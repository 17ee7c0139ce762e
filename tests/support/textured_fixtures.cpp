#include "support/textured_fixtures.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "engine/io/png_writer.h"

namespace countershade::testing {
namespace {

namespace fs = std::filesystem;

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

std::string base64(const std::vector<std::byte>& bytes) {
  static constexpr char kDigits[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    std::uint32_t chunk = 0;
    const std::size_t n = std::min<std::size_t>(3, bytes.size() - i);
    for (std::size_t k = 0; k < 3; ++k)
      chunk = (chunk << 8) | (k < n ? static_cast<std::uint32_t>(bytes[i + k]) : 0u);
    for (std::size_t k = 0; k < 4; ++k) out += k <= n ? kDigits[(chunk >> (18 - 6 * k)) & 63] : '=';
  }
  return out;
}

template <typename T>
void append(std::vector<std::byte>& bytes, const T& value) {
  const std::size_t at = bytes.size();
  bytes.resize(at + sizeof(T));
  std::memcpy(bytes.data() + at, &value, sizeof(T));
}

void pad_to_4(std::vector<std::byte>& bytes, std::byte fill = std::byte{0}) {
  while (bytes.size() % 4 != 0) bytes.push_back(fill);
}

std::string image_name(std::size_t i) {
  return "checker" + std::to_string(i) + ".png";
}

/// The glTF document and its one binary buffer: positions, texcoords (glTF's v runs down) and
/// indices per material as separate primitives; with embed_images the PNGs go into the buffer.
nlohmann::json gltf_document(const TexturedMesh& m, bool embed_images,
                             std::vector<std::byte>& buffer) {
  using nlohmann::json;
  json doc = {{"asset", {{"version", "2.0"}}},
              {"scene", 0},
              {"scenes", {{{"nodes", {0}}}}},
              {"nodes", {{{"mesh", 0}}}}};
  json views = json::array(), accessors = json::array(), primitives = json::array();
  auto add_view = [&](std::size_t offset, std::size_t length) {
    views.push_back({{"buffer", 0}, {"byteOffset", offset}, {"byteLength", length}});
    return views.size() - 1;
  };
  for (std::size_t mat = 0; mat < m.materials.size(); ++mat) {
    // Corners are unshared per primitive: each triangle's three corners get their own vertex.
    std::vector<std::uint32_t> faces;
    for (std::size_t t = 0; t < m.mesh.triangle_count(); ++t)
      if (m.face_material[t] == mat) faces.push_back(static_cast<std::uint32_t>(t));
    const std::size_t corners = faces.size() * 3;
    const std::size_t pos_at = buffer.size();
    float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
    for (std::uint32_t t : faces)
      for (std::uint32_t v : m.mesh.triangles[t]) {
        const Vec3f& p = m.mesh.positions[v];
        const float xyz[3] = {p.x, p.y, p.z};
        for (int k = 0; k < 3; ++k) {
          append(buffer, xyz[k]);
          lo[k] = std::min(lo[k], xyz[k]);
          hi[k] = std::max(hi[k], xyz[k]);
        }
      }
    const std::size_t pos_view = add_view(pos_at, buffer.size() - pos_at);
    const std::size_t uv_at = buffer.size();
    for (std::uint32_t t : faces)
      for (const TexCoord& uv : m.corner_uv[t]) {
        append(buffer, uv.u);
        append(buffer, 1.0f - uv.v);
      }
    const std::size_t uv_view = add_view(uv_at, buffer.size() - uv_at);
    const std::size_t index_at = buffer.size();
    for (std::uint32_t i = 0; i < corners; ++i) append(buffer, i);
    const std::size_t index_view = add_view(index_at, buffer.size() - index_at);
    accessors.push_back({{"bufferView", pos_view},
                         {"componentType", 5126},
                         {"count", corners},
                         {"type", "VEC3"},
                         {"min", {lo[0], lo[1], lo[2]}},
                         {"max", {hi[0], hi[1], hi[2]}}});
    accessors.push_back(
        {{"bufferView", uv_view}, {"componentType", 5126}, {"count", corners}, {"type", "VEC2"}});
    accessors.push_back({{"bufferView", index_view},
                         {"componentType", 5125},
                         {"count", corners},
                         {"type", "SCALAR"}});
    const std::size_t a = accessors.size() - 3;
    primitives.push_back({{"attributes", {{"POSITION", a}, {"TEXCOORD_0", a + 1}}},
                          {"indices", a + 2},
                          {"material", mat}});
  }
  json images = json::array(), textures = json::array(), materials = json::array();
  for (std::size_t i = 0; i < m.images.size(); ++i) {
    if (embed_images) {
      const std::vector<std::byte> png = encode_png(m.images[i].pixels);
      const std::size_t at = buffer.size();
      buffer.insert(buffer.end(), png.begin(), png.end());
      images.push_back({{"bufferView", add_view(at, png.size())}, {"mimeType", "image/png"}});
      pad_to_4(buffer);
    } else {
      images.push_back({{"uri", image_name(i)}});
    }
    textures.push_back({{"source", i}});
  }
  for (const TextureMaterial& mat : m.materials)
    materials.push_back(
        {{"name", mat.name},
         {"pbrMetallicRoughness",
          {{"baseColorTexture", {{"index", *mat.image}}}, {"metallicFactor", 0.0}}}});
  doc["meshes"] = {{{"primitives", primitives}}};
  doc["accessors"] = accessors;
  doc["bufferViews"] = views;
  doc["images"] = images;
  doc["textures"] = textures;
  doc["materials"] = materials;
  return doc;
}

}  // namespace

Image checkerboard(int size, int square, Rgb8 a, Rgb8 b) {
  Image image(size, size);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) image.at(x, y) = ((x / square + y / square) % 2 == 0) ? a : b;
  return image;
}

TexturedFixture TexturedFixture::bumpy_square(int cells, int materials) {
  TexturedFixture f;
  TexturedMesh& m = f.model;
  const int n = cells + 1;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const float x = static_cast<float>(i) / static_cast<float>(cells);
      const float y = static_cast<float>(j) / static_cast<float>(cells);
      // A ridge across the middle, so occlusion (and the shading) varies.
      const float z = 0.3f * std::exp(-40.0f * (x - 0.5f) * (x - 0.5f));
      m.mesh.positions.emplace_back(x, y, z);
    }
  auto uv_of = [&](std::uint32_t v) {
    const Vec3f& p = m.mesh.positions[v];
    return TexCoord{p.x, p.y};
  };
  for (int j = 0; j < cells; ++j)
    for (int i = 0; i < cells; ++i) {
      const auto v00 = static_cast<std::uint32_t>(j * n + i);
      const std::uint32_t v10 = v00 + 1, v01 = v00 + static_cast<std::uint32_t>(n), v11 = v01 + 1;
      const std::uint32_t material = (materials > 1 && 2 * i >= cells) ? 1u : 0u;
      for (const Triangle& t : {Triangle{v00, v10, v11}, Triangle{v00, v11, v01}}) {
        m.mesh.triangles.push_back(t);
        m.corner_uv.push_back({uv_of(t[0]), uv_of(t[1]), uv_of(t[2])});
        m.face_material.push_back(material);
      }
    }
  const Rgb8 colours[][2] = {{{200, 40, 40}, {40, 40, 200}}, {{230, 230, 60}, {20, 120, 20}}};
  for (int k = 0; k < materials; ++k) {
    m.materials.push_back({"checker" + std::to_string(k), {1, 1, 1}, static_cast<std::size_t>(k)});
    m.images.push_back({image_name(static_cast<std::size_t>(k)),
                        checkerboard(32, 4, colours[k][0], colours[k][1])});
  }
  return f;
}

void TexturedFixture::write_images(const fs::path& folder) const {
  for (std::size_t i = 0; i < model.images.size(); ++i)
    write_png(folder / image_name(i), model.images[i].pixels);
}

fs::path TexturedFixture::write_obj(const fs::path& folder) const {
  write_images(folder);
  std::ostringstream mtl;
  for (const TextureMaterial& mat : model.materials)
    mtl << "newmtl " << mat.name << "\nKd 0.8 0.8 0.8\nmap_Kd " << image_name(*mat.image) << "\n\n";
  write_text(folder / "square.mtl", mtl.str());
  std::ostringstream obj;
  obj.precision(9);
  obj << "# a bumpy square\nmtllib square.mtl\n";
  for (const Vec3f& p : model.mesh.positions)
    obj << "v " << p.x << " " << p.y << " " << p.z << "\n";
  for (const Vec3f& p : model.mesh.positions) obj << "vt " << p.x << " " << p.y << "\n";
  std::uint32_t current = ~0u;
  for (std::size_t t = 0; t < model.mesh.triangle_count(); ++t) {
    if (model.face_material[t] != current) {
      current = model.face_material[t];
      obj << "usemtl " << model.materials[current].name << "\n";
    }
    obj << "f";
    for (std::uint32_t v : model.mesh.triangles[t]) obj << " " << v + 1 << "/" << v + 1;
    obj << "\n";
  }
  write_text(folder / "square.obj", obj.str());
  return folder / "square.obj";
}

fs::path TexturedFixture::write_ply(const fs::path& folder, PlyUv uv) const {
  write_images(folder);
  std::ostringstream ply;
  ply.precision(9);
  ply << "ply\nformat ascii 1.0\ncomment TextureFile " << image_name(0) << "\nelement vertex "
      << model.mesh.vertex_count() << "\nproperty float x\nproperty float y\nproperty float z\n";
  if (uv == PlyUv::texture_uv) ply << "property float texture_u\nproperty float texture_v\n";
  if (uv == PlyUv::st) ply << "property float s\nproperty float t\n";
  ply << "element face " << model.mesh.triangle_count()
      << "\nproperty list uchar int vertex_indices\n";
  if (uv == PlyUv::face_texcoord) ply << "property list uchar float texcoord\n";
  ply << "end_header\n";
  for (const Vec3f& p : model.mesh.positions) {
    ply << p.x << " " << p.y << " " << p.z;
    if (uv != PlyUv::face_texcoord) ply << " " << p.x << " " << p.y;
    ply << "\n";
  }
  for (std::size_t t = 0; t < model.mesh.triangle_count(); ++t) {
    const Triangle& tri = model.mesh.triangles[t];
    ply << "3 " << tri[0] << " " << tri[1] << " " << tri[2];
    if (uv == PlyUv::face_texcoord) {
      ply << " 6";
      for (const TexCoord& c : model.corner_uv[t]) ply << " " << c.u << " " << c.v;
    }
    ply << "\n";
  }
  write_text(folder / "square.ply", ply.str());
  return folder / "square.ply";
}

fs::path TexturedFixture::write_gltf(const fs::path& folder) const {
  write_images(folder);
  std::vector<std::byte> buffer;
  nlohmann::json doc = gltf_document(model, false, buffer);
  doc["buffers"] = {{{"byteLength", buffer.size()},
                     {"uri", "data:application/octet-stream;base64," + base64(buffer)}}};
  write_text(folder / "square.gltf", doc.dump(1));
  return folder / "square.gltf";
}

fs::path TexturedFixture::write_glb(const fs::path& folder) const {
  std::vector<std::byte> buffer;
  nlohmann::json doc = gltf_document(model, true, buffer);
  pad_to_4(buffer);
  doc["buffers"] = {{{"byteLength", buffer.size()}}};
  std::string json_text = doc.dump();
  while (json_text.size() % 4 != 0) json_text += ' ';
  std::vector<std::byte> glb;
  append(glb, std::uint32_t{0x46546C67});  // "glTF"
  append(glb, std::uint32_t{2});
  append(glb, static_cast<std::uint32_t>(12 + 8 + json_text.size() + 8 + buffer.size()));
  append(glb, static_cast<std::uint32_t>(json_text.size()));
  append(glb, std::uint32_t{0x4E4F534A});  // "JSON"
  for (char c : json_text) glb.push_back(static_cast<std::byte>(c));
  append(glb, static_cast<std::uint32_t>(buffer.size()));
  append(glb, std::uint32_t{0x004E4942});  // "BIN\0"
  glb.insert(glb.end(), buffer.begin(), buffer.end());
  std::ofstream(folder / "square.glb", std::ios::binary)
      .write(reinterpret_cast<const char*>(glb.data()), static_cast<std::streamsize>(glb.size()));
  return folder / "square.glb";
}

TexturedMesh box_atlas(TriangleMesh mesh, int texels) {
  TexturedMesh m;
  Vec3f lo = mesh.positions.front(), hi = lo;
  for (const Vec3f& p : mesh.positions) {
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
  }
  const float extent = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
  for (const Triangle& t : mesh.triangles) {
    const Vec3f& a = mesh.positions[t[0]];
    const Vec3f n = cross(mesh.positions[t[1]] - a, mesh.positions[t[2]] - a);
    const float c[3] = {std::abs(n.x), std::abs(n.y), std::abs(n.z)};
    const int axis = c[0] >= c[1] && c[0] >= c[2] ? 0 : (c[1] >= c[2] ? 1 : 2);
    const float along[3] = {n.x, n.y, n.z};
    const int row = along[axis] >= 0 ? 0 : 1;
    std::array<TexCoord, 3> uv{};
    for (std::size_t k = 0; k < 3; ++k) {
      const Vec3f q = (mesh.positions[t[k]] - lo) * (1.0f / extent);
      const float qs[3] = {q.x, q.y, q.z};
      const float s = qs[(axis + 1) % 3], r = qs[(axis + 2) % 3];
      uv[k] = {(static_cast<float>(axis) + 0.02f + 0.96f * s) / 3.0f,
               (static_cast<float>(row) + 0.02f + 0.96f * r) / 2.0f};
    }
    m.corner_uv.push_back(uv);
    m.face_material.push_back(0);
  }
  mesh.colors.clear();
  m.mesh = std::move(mesh);
  m.materials.push_back({"checker", {1, 1, 1}, 0});
  m.images.push_back(
      {"checker.png", checkerboard(texels, texels / 64, {200, 180, 160}, {120, 100, 90})});
  return m;
}

}  // namespace countershade::testing
