// The 3MF writer, read back twice: with lib3mf (the library a consumer would use), and
// independently with a reader written here -- the ZIP's end record, central directory and
// local headers parsed by hand, the model part inflated with zlib, and vertices, triangles and
// the m:colorgroup pulled from its XML by a tiny tag scanner. Known answers: a tetrahedron with
// a distinct colour at each vertex, positions in mm, each corner its vertex's colour within
// half an 8-bit step.

#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "engine/base/errors.h"
#include "engine/base/textured_mesh.h"
#include "engine/io/detail/lib3mf_handle.h"
#include "engine/io/mesh_writer.h"
#include "support/io_test_support.h"

namespace countershade::testing {
namespace {

using detail::Lib3mf;

constexpr char kMaterialsNamespace[] =
    "http://schemas.microsoft.com/3dmanufacturing/material/2015/02";
constexpr float kHalfStep = 0.5f / 255.0f;

/// A tetrahedron in mm, outward-facing, with a distinct colour per vertex (no channel a whole
/// 8-bit step, none near a half step where rounding could go either way).
TriangleMesh tetrahedron() {
  TriangleMesh mesh;
  mesh.positions = {{0, 0, 0}, {40.5f, 0, 0}, {0, 25.25f, 0}, {0, 0, 12.125f}};
  mesh.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return mesh;
}
const std::vector<Color3f> kColors = {
    {0.91f, 0.13f, 0.07f}, {0.11f, 0.83f, 0.22f}, {0.17f, 0.23f, 0.97f}, {0.52f, 0.34f, 0.71f}};

// ---- An independent reader: ZIP by hand, inflate with zlib ---------------------------------

std::uint64_t le(const std::string& bytes, std::size_t at, int size) {
  EXPECT_LE(at + static_cast<std::size_t>(size), bytes.size()) << "read past the end at " << at;
  if (at + static_cast<std::size_t>(size) > bytes.size()) return 0;
  std::uint64_t value = 0;
  for (int i = size - 1; i >= 0; --i)
    value = (value << 8) | static_cast<unsigned char>(bytes[at + static_cast<std::size_t>(i)]);
  return value;
}

constexpr std::uint64_t kZip64Marker = 0xFFFFFFFF;

/// Where the central directory starts and how many entries it has: from the end of central
/// directory record (found from the back), or from the ZIP64 end record its locator points to
/// when the 32-bit fields say so (lib3mf writes ZIP64 archives).
std::pair<std::size_t, std::uint64_t> central_directory(const std::string& zip) {
  if (zip.size() < 22) return {0, 0};
  std::size_t end = zip.size() - 22;
  while (end > 0 && le(zip, end, 4) != 0x06054b50) --end;
  if (le(zip, end, 4) != 0x06054b50) {
    ADD_FAILURE() << "no end of central directory record";
    return {0, 0};
  }
  std::uint64_t entries = le(zip, end + 10, 2);
  std::uint64_t offset = le(zip, end + 16, 4);
  if ((offset == kZip64Marker || entries == 0xFFFF) && end >= 20 &&
      le(zip, end - 20, 4) == 0x07064b50) {
    const std::size_t record = le(zip, end - 20 + 8, 8);
    EXPECT_EQ(le(zip, record, 4), 0x06064b50u) << "no ZIP64 end of central directory record";
    entries = le(zip, record + 32, 8);
    offset = le(zip, record + 48, 8);
  }
  return {offset, entries};
}

/// Every entry of a ZIP archive, by name, decompressed: the central directory's entries (their
/// sizes and offsets from the ZIP64 extra field where the 32-bit fields are 0xFFFFFFFF), each
/// one's local header, then the data stored or deflated (raw deflate, zlib's windowBits -15).
std::map<std::string, std::string> unzip(const std::string& zip) {
  std::map<std::string, std::string> files;
  auto [at, entries] = central_directory(zip);
  for (std::uint64_t e = 0; e < entries; ++e) {
    if (le(zip, at, 4) != 0x02014b50) {
      ADD_FAILURE() << "central directory entry " << e << " has no signature";
      return files;
    }
    const std::uint64_t method = le(zip, at + 10, 2);
    std::uint64_t packed = le(zip, at + 20, 4);
    std::uint64_t size = le(zip, at + 24, 4);
    const std::size_t name_length = le(zip, at + 28, 2);
    const std::size_t extra_length = le(zip, at + 30, 2);
    const std::size_t comment_length = le(zip, at + 32, 2);
    std::uint64_t local = le(zip, at + 42, 4);
    const std::string name = zip.substr(at + 46, name_length);
    // ZIP64 extra field (id 1): the 64-bit values of the fields marked 0xFFFFFFFF, in order.
    for (std::size_t x = at + 46 + name_length; x + 4 <= at + 46 + name_length + extra_length;) {
      const std::uint64_t id = le(zip, x, 2);
      const std::size_t length = le(zip, x + 2, 2);
      if (id == 1) {
        std::size_t field = x + 4;
        for (std::uint64_t* value : {&size, &packed, &local}) {
          if (*value == kZip64Marker && field + 8 <= x + 4 + length) {
            *value = le(zip, field, 8);
            field += 8;
          }
        }
      }
      x += 4 + length;
    }
    at += 46 + name_length + extra_length + comment_length;

    EXPECT_EQ(le(zip, local, 4), 0x04034b50u) << name << ": no local header";
    const std::size_t data = local + 30 + le(zip, local + 26, 2) + le(zip, local + 28, 2);
    std::string content;
    if (method == 0) {
      content = zip.substr(data, packed);
    } else if (method == 8) {
      content.resize(size);
      z_stream stream{};
      EXPECT_EQ(inflateInit2(&stream, -15), Z_OK);
      stream.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(zip.data() + data));
      stream.avail_in = static_cast<uInt>(packed);
      stream.next_out = reinterpret_cast<Bytef*>(content.data());
      stream.avail_out = static_cast<uInt>(size);
      EXPECT_EQ(inflate(&stream, Z_FINISH), Z_STREAM_END) << name;
      EXPECT_EQ(stream.total_out, size) << name;
      inflateEnd(&stream);
    } else {
      ADD_FAILURE() << name << ": compression method " << method;
    }
    files[name] = content;
  }
  return files;
}

// ---- An independent reader: XML tags by hand ------------------------------------------------

/// One start or empty tag: its local name (prefix dropped), prefix, attributes.
struct Tag {
  std::string prefix, name;
  std::map<std::string, std::string> attributes;
};

/// The start and empty-element tags of a document in order (end tags, the declaration and
/// comments skipped). Enough for the model part: no CDATA, attributes in double quotes.
std::vector<Tag> tags(const std::string& xml) {
  std::vector<Tag> out;
  for (std::size_t at = xml.find('<'); at != std::string::npos; at = xml.find('<', at + 1)) {
    if (at + 1 >= xml.size() || xml[at + 1] == '/' || xml[at + 1] == '?' || xml[at + 1] == '!')
      continue;
    const std::size_t close = xml.find('>', at);
    if (close == std::string::npos) break;
    std::string inside = xml.substr(at + 1, close - at - 1);
    if (!inside.empty() && inside.back() == '/') inside.pop_back();
    Tag tag;
    std::size_t i = inside.find_first_of(" \t\r\n");
    const std::string qualified = inside.substr(0, i);
    const std::size_t colon = qualified.find(':');
    tag.prefix = colon == std::string::npos ? "" : qualified.substr(0, colon);
    tag.name = colon == std::string::npos ? qualified : qualified.substr(colon + 1);
    while (i != std::string::npos && i < inside.size()) {
      const std::size_t key_start = inside.find_first_not_of(" \t\r\n", i);
      if (key_start == std::string::npos) break;
      const std::size_t equals = inside.find('=', key_start);
      const std::size_t open = inside.find('"', equals);
      const std::size_t end = inside.find('"', open + 1);
      if (equals == std::string::npos || open == std::string::npos || end == std::string::npos)
        break;
      tag.attributes[inside.substr(key_start, equals - key_start)] =
          inside.substr(open + 1, end - open - 1);
      i = end + 1;
    }
    out.push_back(std::move(tag));
  }
  return out;
}

struct XmlModel {
  std::string unit;
  std::map<std::string, std::string> namespaces;     // prefix -> URI
  std::vector<std::vector<float>> objects_vertices;  // x y z ... per object
  struct Corner {
    std::uint32_t vertex;
    std::optional<Color3f> color;
  };
  std::vector<std::vector<std::array<Corner, 3>>> objects_triangles;
  std::size_t build_items = 0;
  std::string colorgroup_prefix;
};

/// "#RRGGBB" or "#RRGGBBAA" as a [0, 1] colour.
Color3f hex_color(const std::string& text) {
  EXPECT_TRUE(text.size() == 7 || text.size() == 9) << text;
  const auto channel = [&](std::size_t at) {
    return static_cast<float>(std::stoi(text.substr(at, 2), nullptr, 16)) / 255.0f;
  };
  return {channel(1), channel(3), channel(5)};
}

/// Vertices, triangles with each corner's colour (through pid and p1/p2/p3 into the colour
/// groups), build items, the unit and namespaces of a 3MF model part.
XmlModel read_model(const std::string& xml) {
  XmlModel model;
  std::map<std::string, std::vector<Color3f>> groups;  // id -> colours
  std::string group;
  const std::vector<Tag> all = tags(xml);
  for (const Tag& tag : all) {
    if (tag.name == "model") {
      model.unit = tag.attributes.contains("unit") ? tag.attributes.at("unit") : "millimeter";
      for (const auto& [key, value] : tag.attributes)
        if (key.starts_with("xmlns:")) model.namespaces[key.substr(6)] = value;
    } else if (tag.name == "colorgroup") {
      group = tag.attributes.at("id");
      model.colorgroup_prefix = tag.prefix;
    } else if (tag.name == "color" && !group.empty()) {
      groups[group].push_back(hex_color(tag.attributes.at("color")));
    } else if (tag.name == "object") {
      group.clear();
      model.objects_vertices.emplace_back();
      model.objects_triangles.emplace_back();
    } else if (tag.name == "vertex") {
      for (const char* axis : {"x", "y", "z"})
        model.objects_vertices.back().push_back(std::stof(tag.attributes.at(axis)));
    } else if (tag.name == "triangle") {
      std::array<XmlModel::Corner, 3> corners{};
      const auto pid = tag.attributes.find("pid");
      for (int k = 0; k < 3; ++k) {
        corners[k].vertex =
            static_cast<std::uint32_t>(std::stoul(tag.attributes.at("v" + std::to_string(k + 1))));
        const auto p = tag.attributes.find("p" + std::to_string(k + 1));
        // p2 and p3 default to p1 (3MF core: a triangle of one property).
        const auto p_any = p != tag.attributes.end() ? p : tag.attributes.find("p1");
        if (pid != tag.attributes.end() && p_any != tag.attributes.end() &&
            groups.contains(pid->second)) {
          const auto& colours = groups.at(pid->second);
          const std::size_t index = std::stoul(p_any->second);
          EXPECT_LT(index, colours.size());
          if (index < colours.size()) corners[k].color = colours[index];
        }
      }
      model.objects_triangles.back().push_back(corners);
    } else if (tag.name == "item") {
      ++model.build_items;
    }
  }
  return model;
}

void expect_near_color(const Color3f& got, const Color3f& want, const std::string& where) {
  EXPECT_NEAR(got.r, want.r, kHalfStep) << where;
  EXPECT_NEAR(got.g, want.g, kHalfStep) << where;
  EXPECT_NEAR(got.b, want.b, kHalfStep) << where;
}

Color3f from_srgb(const NMR::MODELMESHCOLOR_SRGB& c) {
  return {c.m_Red / 255.0f, c.m_Green / 255.0f, c.m_Blue / 255.0f};
}

/// The mesh objects of a file as lib3mf reads them.
struct Lib3mfRead {
  Lib3mf model;
  std::vector<Lib3mf> objects;
  std::size_t build_items = 0;
  DWORD unit = 0;
};

/// Steps a lib3mf iterator with its move_next function, calling visit() at each item.
template <typename MoveNext, typename Visit>
void for_each_item(const Lib3mf& iterator, MoveNext move_next, Visit visit) {
  for (BOOL more = false;;) {
    detail::check(move_next(iterator.get(), &more), iterator.get(), "movenext");
    if (!more) return;
    visit();
  }
}

Lib3mfRead read_with_lib3mf(const std::filesystem::path& path) {
  Lib3mfRead read;
  detail::check(NMR::lib3mf_createmodel(read.model.out()), nullptr, "createmodel");
  Lib3mf reader;
  detail::check(NMR::lib3mf_model_queryreader(read.model.get(), "3mf", reader.out()),
                read.model.get(), "queryreader");
  detail::check(NMR::lib3mf_reader_readfromfileutf8(reader.get(), path.c_str()), reader.get(),
                "readfromfile");
  detail::check(NMR::lib3mf_model_getunit(read.model.get(), &read.unit), read.model.get(),
                "getunit");
  Lib3mf meshes;
  detail::check(NMR::lib3mf_model_getmeshobjects(read.model.get(), meshes.out()), read.model.get(),
                "getmeshobjects");
  for_each_item(meshes, NMR::lib3mf_resourceiterator_movenext, [&] {
    Lib3mf object;
    detail::check(NMR::lib3mf_resourceiterator_getcurrent(meshes.get(), object.out()), meshes.get(),
                  "getcurrent");
    read.objects.push_back(std::move(object));
  });
  Lib3mf items;
  detail::check(NMR::lib3mf_model_getbuilditems(read.model.get(), items.out()), read.model.get(),
                "getbuilditems");
  for_each_item(items, NMR::lib3mf_builditemiterator_movenext, [&] { ++read.build_items; });
  return read;
}

/// Vertices and per-corner colours of one mesh object, checked against mesh and colours.
void expect_object_matches(const Lib3mf& object, const TriangleMesh& mesh,
                           std::span<const Color3f> colors, const std::string& where) {
  DWORD vertex_count = 0, triangle_count = 0;
  detail::check(NMR::lib3mf_meshobject_getvertexcount(object.get(), &vertex_count), object.get(),
                "getvertexcount");
  detail::check(NMR::lib3mf_meshobject_gettrianglecount(object.get(), &triangle_count),
                object.get(), "gettrianglecount");
  ASSERT_EQ(vertex_count, mesh.vertex_count()) << where;
  ASSERT_EQ(triangle_count, mesh.triangle_count()) << where;
  std::vector<NMR::MODELMESHVERTEX> vertices(vertex_count);
  detail::check(
      NMR::lib3mf_meshobject_getvertices(object.get(), vertices.data(), vertex_count, nullptr),
      object.get(), "getvertices");
  for (std::size_t v = 0; v < vertex_count; ++v) {
    EXPECT_NEAR(vertices[v].m_fPosition[0], mesh.positions[v].x, 1e-4) << where << " v" << v;
    EXPECT_NEAR(vertices[v].m_fPosition[1], mesh.positions[v].y, 1e-4) << where << " v" << v;
    EXPECT_NEAR(vertices[v].m_fPosition[2], mesh.positions[v].z, 1e-4) << where << " v" << v;
  }
  std::vector<NMR::MODELMESHTRIANGLE> triangles(triangle_count);
  detail::check(NMR::lib3mf_meshobject_gettriangleindices(object.get(), triangles.data(),
                                                          triangle_count, nullptr),
                object.get(), "gettriangleindices");
  Lib3mf handler;
  detail::check(NMR::lib3mf_meshobject_createpropertyhandler(object.get(), handler.out()),
                object.get(), "createpropertyhandler");
  std::vector<NMR::MODELMESH_TRIANGLECOLOR_SRGB> corners(triangle_count);
  detail::check(NMR::lib3mf_propertyhandler_getcolorarray(handler.get(), corners.data()),
                handler.get(), "getcolorarray");
  for (std::size_t t = 0; t < triangle_count; ++t) {
    for (std::size_t k = 0; k < 3; ++k) {
      const std::uint32_t v = mesh.triangles[t][k];
      EXPECT_EQ(triangles[t].m_nIndices[k], v) << where << " t" << t;
      EXPECT_EQ(corners[t].m_Colors[k].m_Alpha, 255) << where << " t" << t << " corner " << k;
      expect_near_color(from_srgb(corners[t].m_Colors[k]), colors[v],
                        where + " t" + std::to_string(t) + " corner " + std::to_string(k));
    }
  }
}

/// The same checks on the XML of the independent reader.
void expect_xml_object_matches(const XmlModel& model, std::size_t object, const TriangleMesh& mesh,
                               std::span<const Color3f> colors) {
  ASSERT_LT(object, model.objects_vertices.size());
  const auto& xyz = model.objects_vertices[object];
  ASSERT_EQ(xyz.size(), 3 * mesh.vertex_count());
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    EXPECT_NEAR(xyz[3 * v], mesh.positions[v].x, 1e-4) << "object " << object << " v" << v;
    EXPECT_NEAR(xyz[3 * v + 1], mesh.positions[v].y, 1e-4) << "object " << object << " v" << v;
    EXPECT_NEAR(xyz[3 * v + 2], mesh.positions[v].z, 1e-4) << "object " << object << " v" << v;
  }
  const auto& triangles = model.objects_triangles[object];
  ASSERT_EQ(triangles.size(), mesh.triangle_count());
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    for (std::size_t k = 0; k < 3; ++k) {
      const std::uint32_t v = mesh.triangles[t][k];
      EXPECT_EQ(triangles[t][k].vertex, v);
      ASSERT_TRUE(triangles[t][k].color) << "object " << object << " t" << t << " corner " << k;
      expect_near_color(*triangles[t][k].color, colors[v],
                        "xml t" + std::to_string(t) + " corner " + std::to_string(k));
    }
  }
}

TEST(ThreemfWriter, TetrahedronReadsBackWithLib3mf) {
  ScratchDir dir;
  const TriangleMesh mesh = tetrahedron();
  write_3mf(dir / "t.3mf", mesh, kColors);
  const Lib3mfRead read = read_with_lib3mf(dir / "t.3mf");
  EXPECT_EQ(read.unit, static_cast<DWORD>(NMR::MODELUNIT_MILLIMETER));
  ASSERT_EQ(read.objects.size(), 1u);
  EXPECT_EQ(read.build_items, 1u);
  expect_object_matches(read.objects[0], mesh, kColors, "lib3mf");
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"t.3mf"});  // no temporary left
}

TEST(ThreemfWriter, TetrahedronReadsBackWithAnIndependentZipAndXmlReader) {
  ScratchDir dir;
  const TriangleMesh mesh = tetrahedron();
  write_3mf(dir / "t.3mf", mesh, kColors);
  const std::map<std::string, std::string> files = unzip(read_bytes(dir / "t.3mf"));
  ASSERT_TRUE(files.contains("3D/3dmodel.model"));
  ASSERT_TRUE(files.contains("[Content_Types].xml"));
  ASSERT_TRUE(files.contains("_rels/.rels"));
  EXPECT_NE(files.at("_rels/.rels").find("/3D/3dmodel.model"), std::string::npos);
  const XmlModel model = read_model(files.at("3D/3dmodel.model"));
  EXPECT_EQ(model.unit, "millimeter");
  EXPECT_EQ(model.build_items, 1u);
  // The colours are the Materials and Properties extension's colorgroup.
  ASSERT_FALSE(model.colorgroup_prefix.empty());
  ASSERT_TRUE(model.namespaces.contains(model.colorgroup_prefix));
  EXPECT_EQ(model.namespaces.at(model.colorgroup_prefix), kMaterialsNamespace);
  ASSERT_EQ(model.objects_vertices.size(), 1u);
  expect_xml_object_matches(model, 0, mesh, kColors);
}

TEST(ThreemfWriter, OneObjectAndOneBuildItemPerPart) {
  ScratchDir dir;
  const TriangleMesh first = tetrahedron();
  TriangleMesh second = tetrahedron();
  for (Vec3f& p : second.positions) p.x += 100.0f;
  const std::vector<Color3f> second_colors = {
      {0.2f, 0.2f, 0.2f}, {0.4f, 0.4f, 0.4f}, {0.6f, 0.6f, 0.6f}, {0.8f, 0.8f, 0.8f}};
  const std::vector<MeshPart> parts = {{first, kColors}, {second, second_colors}};
  write_3mf(dir / "b.3mf", parts);

  const Lib3mfRead read = read_with_lib3mf(dir / "b.3mf");
  ASSERT_EQ(read.objects.size(), 2u);
  EXPECT_EQ(read.build_items, 2u);
  expect_object_matches(read.objects[0], first, kColors, "part 1");
  expect_object_matches(read.objects[1], second, second_colors, "part 2");

  const XmlModel model = read_model(unzip(read_bytes(dir / "b.3mf")).at("3D/3dmodel.model"));
  EXPECT_EQ(model.build_items, 2u);
  expect_xml_object_matches(model, 0, first, kColors);
  expect_xml_object_matches(model, 1, second, second_colors);
}

TEST(ThreemfWriter, ClampsColoursAndRefusesBadInputWritingNothing) {
  ScratchDir dir;
  const TriangleMesh mesh = tetrahedron();
  const std::vector<Color3f> wild(4, Color3f{2.0f, -1.0f, std::nanf("")});
  write_3mf(dir / "c.3mf", mesh, wild);
  const XmlModel model = read_model(unzip(read_bytes(dir / "c.3mf")).at("3D/3dmodel.model"));
  expect_xml_object_matches(model, 0, mesh, std::vector<Color3f>(4, Color3f{1, 0, 0}));

  ScratchDir empty;
  EXPECT_THROW(write_3mf(empty / "x.3mf", mesh, std::vector<Color3f>(3)), std::invalid_argument);
  TriangleMesh broken = mesh;
  broken.triangles[0][1] = 9;
  EXPECT_THROW(write_3mf(empty / "x.3mf", broken, kColors), std::invalid_argument);
  EXPECT_TRUE(empty.entries().empty());
  EXPECT_THROW(write_3mf(empty / "missing" / "x.3mf", mesh, kColors), IoError);
  EXPECT_TRUE(empty.entries().empty());
}

/// The tetrahedron textured: faces 0 and 1 sample a 2 x 2 image, faces 2 and 3 are of a
/// material without one (their corners keep vertex colours).
TexturedMesh textured_tetrahedron() {
  TexturedMesh textured;
  textured.mesh = tetrahedron();
  textured.corner_uv = {{TexCoord{0, 0}, TexCoord{1, 0}, TexCoord{0, 1}},
                        {TexCoord{0.25f, 0.25f}, TexCoord{0.75f, 0.25f}, TexCoord{0.5f, 1.5f}},
                        {},
                        {}};
  textured.face_material = {0, 0, 1, 1};
  textured.materials = {{"skin", {1, 1, 1}, 0}, {"plain", {1, 1, 1}, std::nullopt}};
  TextureImage image{.file = "skin.png", .pixels = Image(2, 2, Rgb8{255, 0, 0})};
  image.pixels.at(1, 1) = Rgb8{0, 0, 255};
  textured.images.push_back(image);
  return textured;
}

TEST(ThreemfWriter, TexturedMeshGetsATexture2dAndCornerColoursElsewhere) {
  ScratchDir dir;
  const TexturedMesh textured = textured_tetrahedron();
  write_textured_3mf(dir / "x.3mf", textured, kColors);

  // lib3mf: texture coordinates on the image's faces, corner colours on the others.
  const Lib3mfRead read = read_with_lib3mf(dir / "x.3mf");
  ASSERT_EQ(read.objects.size(), 1u);
  Lib3mf handler;
  detail::check(NMR::lib3mf_meshobject_createpropertyhandler(read.objects[0].get(), handler.out()),
                read.objects[0].get(), "createpropertyhandler");
  for (DWORD t = 0; t < 2; ++t) {
    NMR::MODELMESHTEXTURE2D uv{};
    detail::check(NMR::lib3mf_propertyhandler_gettexture(handler.get(), t, &uv), handler.get(),
                  "gettexture");
    EXPECT_NE(uv.m_nTextureID, 0u) << "t" << t;
    for (std::size_t k = 0; k < 3; ++k) {
      EXPECT_FLOAT_EQ(uv.m_fU[k], textured.corner_uv[t][k].u) << "t" << t;
      EXPECT_FLOAT_EQ(uv.m_fV[k], textured.corner_uv[t][k].v) << "t" << t;
    }
  }
  for (DWORD t = 2; t < 4; ++t) {
    NMR::MODELMESH_TRIANGLECOLOR_SRGB corners{};
    detail::check(NMR::lib3mf_propertyhandler_getcolor(handler.get(), t, &corners), handler.get(),
                  "getcolor");
    for (std::size_t k = 0; k < 3; ++k)
      expect_near_color(from_srgb(corners.m_Colors[k]), kColors[textured.mesh.triangles[t][k]],
                        "t" + std::to_string(t));
  }

  // By hand: the PNG is a part of the package with the 3D texture relationship, and the model
  // has a texture2d naming it and a texture2dgroup.
  const std::map<std::string, std::string> files = unzip(read_bytes(dir / "x.3mf"));
  const std::string& xml = files.at("3D/3dmodel.model");
  std::optional<std::string> texture_path;
  bool group = false;
  for (const Tag& tag : tags(xml)) {
    if (tag.name == "texture2d") {
      texture_path = tag.attributes.at("path");
      EXPECT_EQ(tag.attributes.at("contenttype"), "image/png");
    }
    if (tag.name == "texture2dgroup") group = true;
  }
  ASSERT_TRUE(texture_path);
  EXPECT_TRUE(group);
  ASSERT_TRUE(files.contains(texture_path->substr(1))) << *texture_path;
  EXPECT_EQ(files.at(texture_path->substr(1)).substr(1, 3), "PNG");
  bool related = false;
  for (const auto& [name, content] : files)
    if (name.ends_with(".rels") && content.find(*texture_path) != std::string::npos &&
        content.find("3dtexture") != std::string::npos)
      related = true;
  EXPECT_TRUE(related) << "no 3D texture relationship names " << *texture_path;
}

}  // namespace
}  // namespace countershade::testing
