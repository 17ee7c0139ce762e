// Writers: the VRML output parsed back by a small VRML reader written here (coordinates,
// indices with -1 terminators, per-vertex colours, the flags ZPrint needs), and the binary PLY
// output read back by the engine's reader, float fields included. Vertex order is kept.

#include "engine/io/mesh_writer.h"

#include <gtest/gtest.h>

#include <sstream>

#include "engine/base/errors.h"
#include "engine/io/mesh_reader.h"
#include "support/io_test_support.h"
#include "support/test_meshes.h"

namespace countershade::testing {
namespace {

/// What a VRML 2.0 IndexedFaceSet says, as far as ZPrint cares.
struct VrmlFaceSet {
  std::string first_line;
  std::vector<float> points;
  std::vector<float> colors;
  std::vector<long> coord_index;
  std::map<std::string, std::string> flags;  // solid, colorPerVertex, ...
};

/// A minimal reader for the subset write_vrml emits: fields are found by name, arrays are the
/// numbers between the following '[' and ']' (commas are separators).
VrmlFaceSet parse_vrml(const std::string& text) {
  VrmlFaceSet set;
  set.first_line = text.substr(0, text.find('\n'));
  std::string body;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    body += line.substr(0, line.find('#')) + "\n";  // comments run to the end of the line
  }
  for (char& c : body) {
    if (c == ',') c = ' ';
  }
  std::istringstream in(body);
  std::vector<std::string> tokens;
  for (std::string token; in >> token;) tokens.push_back(token);
  const auto array_after = [&](std::size_t i, auto& out) {
    while (i < tokens.size() && tokens[i] != "[") ++i;
    for (++i; i < tokens.size() && tokens[i] != "]"; ++i) {
      std::istringstream value(tokens[i]);
      typename std::decay_t<decltype(out)>::value_type v;
      value >> v;
      EXPECT_TRUE(value.eof() && !value.fail()) << "not a number: " << tokens[i];
      out.push_back(v);
    }
  };
  for (std::size_t i = 0; i + 1 < tokens.size(); ++i) {
    if (tokens[i] == "point" && tokens[i + 1] == "[") array_after(i, set.points);
    if (tokens[i] == "color" && tokens[i + 1] == "[") array_after(i, set.colors);
    if (tokens[i] == "coordIndex") array_after(i, set.coord_index);
    if (tokens[i] == "solid" || tokens[i] == "colorPerVertex" || tokens[i] == "colorPerFace") {
      set.flags[tokens[i]] = tokens[i + 1];
    }
  }
  return set;
}

std::vector<Color3f> gradient(const TriangleMesh& mesh) {
  std::vector<Color3f> colors;
  for (std::size_t i = 0; i < mesh.vertex_count(); ++i) {
    const float t = static_cast<float>(i) / static_cast<float>(mesh.vertex_count());
    colors.push_back({t, 1.0f - t, 0.5f});
  }
  return colors;
}

TEST(VrmlWriter, ParsesBackToTheSameMeshAndColours) {
  ScratchDir dir;
  const TriangleMesh mesh = make_bumpy_sphere(50.0, 3, 2.0, 5.0);
  const std::vector<Color3f> colors = gradient(mesh);
  write_vrml(dir / "part.wrl", mesh, colors);
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"part.wrl"});

  const VrmlFaceSet set = parse_vrml(read_bytes(dir / "part.wrl"));
  EXPECT_EQ(set.first_line, "#VRML V2.0 utf8");
  EXPECT_EQ(set.flags.at("colorPerVertex"), "TRUE");
  EXPECT_EQ(set.flags.at("solid"), "TRUE");
  ASSERT_EQ(set.points.size(), 3 * mesh.vertex_count());
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    ASSERT_EQ(Vec3f(set.points[3 * v], set.points[3 * v + 1], set.points[3 * v + 2]),
              mesh.positions[v])
        << "vertex " << v;
  }
  ASSERT_EQ(set.colors.size(), 3 * mesh.vertex_count());
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    ASSERT_EQ((Color3f{set.colors[3 * v], set.colors[3 * v + 1], set.colors[3 * v + 2]}),
              colors[v]);
  }
  ASSERT_EQ(set.coord_index.size(), 4 * mesh.triangle_count());
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t) {
    for (int c = 0; c < 3; ++c) ASSERT_EQ(set.coord_index[4 * t + c], mesh.triangles[t][c]);
    ASSERT_EQ(set.coord_index[4 * t + 3], -1);
  }
}

TEST(VrmlWriter, ClampsColoursIntoTheUnitRange) {
  ScratchDir dir;
  const TriangleMesh mesh = make_plane(1.0, 1);
  std::vector<Color3f> colors(mesh.vertex_count(), Color3f{2.0f, -1.0f, std::nanf("")});
  write_vrml(dir / "c.wrl", mesh, colors);
  const VrmlFaceSet set = parse_vrml(read_bytes(dir / "c.wrl"));
  EXPECT_EQ(set.colors[0], 1.0f);
  EXPECT_EQ(set.colors[1], 0.0f);
  EXPECT_EQ(set.colors[2], 0.0f);
}

TEST(VrmlWriter, RefusesColoursOfTheWrongLengthAndWritesNothing) {
  ScratchDir dir;
  const TriangleMesh mesh = make_plane(1.0, 2);
  const std::vector<Color3f> short_colors(3);
  EXPECT_THROW(write_vrml(dir / "x.wrl", mesh, short_colors), std::invalid_argument);
  EXPECT_THROW(write_vrml(dir / "x.wrl", mesh, {}), std::invalid_argument);
  TriangleMesh broken = mesh;
  broken.triangles[0][1] = 999;
  EXPECT_THROW(write_vrml(dir / "x.wrl", broken, gradient(mesh)), std::invalid_argument);
  EXPECT_TRUE(dir.entries().empty());
  EXPECT_THROW(write_vrml(dir / "missing" / "x.wrl", mesh, gradient(mesh)), IoError);
}

TEST(PlyWriter, ReadsBackWithColoursAndFields) {
  ScratchDir dir;
  const TriangleMesh mesh = make_bumpy_sphere(20.0, 3, 1.0, 4.0);
  const std::vector<Color3f> colors = gradient(mesh);
  std::vector<float> ao(mesh.vertex_count()), blurred(mesh.vertex_count());
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    ao[v] = static_cast<float>(v % 101) / 100.0f;
    blurred[v] = -1.5f * static_cast<float>(v);
  }
  const NamedField fields[] = {{"ao", ao}, {"blurred", blurred}};
  write_ply(dir / "fields.ply", mesh, colors, fields);

  const std::string bytes = read_bytes(dir / "fields.ply");
  EXPECT_TRUE(bytes.starts_with("ply\nformat binary_little_endian 1.0\n"));
  const std::string header = bytes.substr(0, bytes.find("end_header"));
  for (const char* line :
       {"property float x\n", "property uchar red\n", "property uchar green\n",
        "property uchar blue\n", "property float ao\n", "property float blurred\n",
        "property list uchar int vertex_indices\n"}) {
    EXPECT_NE(header.find(line), std::string::npos) << line;
  }

  std::vector<VertexFieldValues> read_fields;
  const ReadResult read = read_ply_with_fields(dir / "fields.ply", read_fields);
  expect_same_mesh(read.mesh, [&] {
    TriangleMesh expected = mesh;
    expected.colors = colors;
    return expected;
  }());
  ASSERT_EQ(read_fields.size(), 2u);
  EXPECT_EQ(read_fields[0].name, "ao");
  EXPECT_EQ(read_fields[0].values, ao);
  EXPECT_EQ(read_fields[1].name, "blurred");
  EXPECT_EQ(read_fields[1].values, blurred);
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    ASSERT_EQ(read.mesh.colors[v].r * 255.0f, static_cast<float>(to_byte(colors[v].r)));
  }
}

TEST(PlyWriter, WithoutColoursOrFields) {
  ScratchDir dir;
  const TriangleMesh mesh = make_icosphere(3.0, 2);
  write_ply(dir / "plain.ply", mesh, {});
  const ReadResult read = read_mesh(dir / "plain.ply");
  expect_same_mesh(read.mesh, mesh);
  EXPECT_FALSE(read.mesh.has_colors());
  EXPECT_EQ(read_bytes(dir / "plain.ply").find("red"), std::string::npos);
}

TEST(PlyWriter, RefusesBadFields) {
  ScratchDir dir;
  const TriangleMesh mesh = make_plane(1.0, 1);
  const std::vector<float> values(mesh.vertex_count());
  const std::vector<float> too_few(1);
  const NamedField clash[] = {{"x", values}};
  const NamedField spaced[] = {{"two words", values}};
  const NamedField twice[] = {{"ao", values}, {"ao", values}};
  const NamedField short_field[] = {{"ao", too_few}};
  EXPECT_THROW(write_ply(dir / "a.ply", mesh, {}, clash), std::invalid_argument);
  EXPECT_THROW(write_ply(dir / "a.ply", mesh, {}, spaced), std::invalid_argument);
  EXPECT_THROW(write_ply(dir / "a.ply", mesh, {}, twice), std::invalid_argument);
  EXPECT_THROW(write_ply(dir / "a.ply", mesh, {}, short_field), std::invalid_argument);
  EXPECT_TRUE(dir.entries().empty());
}

TEST(Writers, LargeMeshKeepsVertexOrder) {
  ScratchDir dir;
  const TriangleMesh mesh = make_icosphere(80.0, 6);
  const std::vector<Color3f> colors = gradient(mesh);
  write_ply(dir / "big.ply", mesh, colors);
  write_vrml(dir / "big.wrl", mesh, colors);
  const ReadResult ply = read_mesh(dir / "big.ply");
  EXPECT_EQ(ply.mesh.positions, mesh.positions);
  EXPECT_EQ(ply.mesh.triangles, mesh.triangles);
  const VrmlFaceSet wrl = parse_vrml(read_bytes(dir / "big.wrl"));
  EXPECT_EQ(wrl.points.size(), 3 * mesh.vertex_count());
  EXPECT_EQ(wrl.coord_index.size(), 4 * mesh.triangle_count());
}

}  // namespace
}  // namespace countershade::testing
