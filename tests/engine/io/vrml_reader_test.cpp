// VRML 2.0 reading: what write_vrml writes reads back unchanged, the forms other writers use
// (Transforms, DEF/USE, colorIndex, per-face colour, ccw FALSE) give the answers worked out by
// hand, and malformed files fail naming the file and the line.

#include <gtest/gtest.h>

#include <cmath>

#include "engine/io/mesh_reader.h"
#include "engine/io/mesh_writer.h"
#include "support/io_test_support.h"
#include "support/test_meshes.h"

namespace countershade::testing {
namespace {

/// An icosphere with coordinates that are not round numbers, and a colour per vertex.
TriangleMesh coloured_part(float shift_mm) {
  TriangleMesh mesh = with_colors(make_icosphere(7.3, 2));
  for (Vec3f& p : mesh.positions) p = {p.x / 3 + shift_mm, p.y * 1.1f, p.z + 0.017f};
  return mesh;
}

TEST(VrmlReader, WhatTheWriterWritesReadsBackUnchanged) {
  ScratchDir dir;
  const TriangleMesh mesh = coloured_part(0.1f);
  write_vrml(dir / "part.wrl", mesh, mesh.colors);
  const ReadResult read = read_mesh(dir / "part.wrl");
  // The writer prints the shortest text that reads back to the same float: exact equality.
  expect_same_mesh(read.mesh, mesh);
  for (std::size_t i = 0; i < mesh.colors.size(); ++i)
    ASSERT_EQ(read.mesh.colors[i], mesh.colors[i]);
  EXPECT_EQ(read.stats.format, MeshFormat::wrl);
  EXPECT_TRUE(read.stats.had_colors);
  EXPECT_EQ(read.stats.polygons_read, mesh.triangle_count());
}

TEST(VrmlReader, SeveralShapesBecomeOneMeshInTheirOrder) {
  ScratchDir dir;
  const TriangleMesh a = coloured_part(0);
  const TriangleMesh b = with_colors(make_box({10, 0, 0}, {12.5f, 3, 4}));
  const MeshPart parts[] = {{.mesh = a, .colors = a.colors}, {.mesh = b, .colors = b.colors}};
  write_vrml(dir / "build.wrl", parts);
  const ReadResult read = read_mesh(dir / "build.wrl");
  ASSERT_EQ(read.mesh.vertex_count(), a.vertex_count() + b.vertex_count());
  ASSERT_EQ(read.mesh.triangle_count(), a.triangle_count() + b.triangle_count());
  const auto base = static_cast<std::uint32_t>(a.vertex_count());
  for (std::size_t i = 0; i < b.vertex_count(); ++i) {
    EXPECT_EQ(read.mesh.positions[base + i], b.positions[i]);
    EXPECT_EQ(read.mesh.colors[base + i], b.colors[i]);
  }
  const Triangle& last = b.triangles.back();
  EXPECT_EQ(read.mesh.triangles.back(), (Triangle{last[0] + base, last[1] + base, last[2] + base}));
}

TEST(VrmlReader, FoundByItsHeaderWhateverTheName) {
  ScratchDir dir;
  const TriangleMesh mesh = coloured_part(0);
  write_vrml(dir / "part.wrl", mesh, mesh.colors);
  std::filesystem::copy_file(dir / "part.wrl", dir / "part.data");
  EXPECT_EQ(read_mesh(dir / "part.data").stats.format, MeshFormat::wrl);
  EXPECT_EQ(probe_mesh(dir / "part.wrl").format, MeshFormat::wrl);
  EXPECT_EQ(format_from_extension("PART.WRL"), MeshFormat::wrl);
}

const std::string kTriangle =
    "coord Coordinate { point [ 0 0 0, 1 0 0, 0 1 0 ] } coordIndex [ 0 1 2 ]";

TEST(VrmlReader, TransformsNestInTheStandardOrder) {
  // Outer: translation (10, 0, 0). Inner: scale 2 about center (1, 0, 0), then a quarter turn
  // about Z, then translation (0, 0, 5). A point p goes to T_out (T_in C R S C^-1 p).
  const std::string text =
      "#VRML V2.0 utf8\n"
      "Transform { translation 10 0 0 children [\n"
      "  Transform { translation 0 0 5 rotation 0 0 1 1.5707963267948966 scale 2 2 2\n"
      "              center 1 0 0 children Shape { geometry IndexedFaceSet {\n" +
      kTriangle + " } } }\n] }\n";
  const ReadResult read = read_text(text, MeshFormat::wrl);
  ASSERT_EQ(read.mesh.vertex_count(), 3u);
  // (0,0,0): minus center (-1,0,0), scaled (-2,0,0), turned (0,-2,0), plus center (1,-2,0),
  // plus (0,0,5) and (10,0,0): (11,-2,5). (1,0,0) stays at the center: (11,0,5).
  // (0,1,0): (-1,1,0) -> (-2,2,0) -> (-2,-2,0) -> (-1,-2,0) -> (9,-2,5).
  const Vec3f expected[] = {{11, -2, 5}, {11, 0, 5}, {9, -2, 5}};
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(read.mesh.positions[i].x, expected[i].x, 1e-5) << i;
    EXPECT_NEAR(read.mesh.positions[i].y, expected[i].y, 1e-5) << i;
    EXPECT_NEAR(read.mesh.positions[i].z, expected[i].z, 1e-5) << i;
  }
  EXPECT_FALSE(read.stats.had_colors);
  EXPECT_EQ(read.mesh.triangles.front(), (Triangle{0, 1, 2}));  // a turn keeps the winding
}

TEST(VrmlReader, AMirrorOrCcwFalseReversesTheWindingAndBothCancel) {
  auto first = [](const std::string& ifs_extra, const std::string& scale) {
    const std::string text = "#VRML V2.0 utf8\nTransform { scale " + scale +
                             " children [ Shape { geometry IndexedFaceSet { " + ifs_extra + " " +
                             kTriangle + " } } ] }\n";
    return read_text(text, MeshFormat::wrl).mesh.triangles.front();
  };
  EXPECT_EQ(first("", "1 1 1"), (Triangle{0, 1, 2}));
  EXPECT_EQ(first("ccw FALSE", "1 1 1"), (Triangle{2, 1, 0}));
  EXPECT_EQ(first("", "-1 1 1"), (Triangle{2, 1, 0}));
  EXPECT_EQ(first("ccw FALSE", "-1 1 1"), (Triangle{0, 1, 2}));
}

TEST(VrmlReader, DefAndUseRepeatAShapeInEachPlace) {
  const std::string text =
      "#VRML V2.0 utf8\n"
      "DEF Part Shape { geometry IndexedFaceSet { " +
      kTriangle +
      " } }\n"
      "Transform { translation 0 0 7 children USE Part }\n";
  const ReadResult read = read_text(text, MeshFormat::wrl);
  ASSERT_EQ(read.mesh.vertex_count(), 6u);
  ASSERT_EQ(read.mesh.triangle_count(), 2u);
  EXPECT_EQ(read.mesh.positions[4], (Vec3f{1, 0, 7}));
  EXPECT_EQ(read.mesh.triangles[1], (Triangle{3, 4, 5}));
}

TEST(VrmlReader, ColorIndexGivesEachCornerItsColourSplittingVerticesThatDiffer) {
  // A square of two triangles sharing the diagonal 0-2; vertex 0 is red in the first face and
  // green in the second, vertex 2 blue in both.
  const std::string text =
      "#VRML V2.0 utf8\n"
      "Shape { geometry IndexedFaceSet {\n"
      "  coord Coordinate { point [ 0 0 0, 1 0 0, 1 1 0, 0 1 0 ] }\n"
      "  color Color { color [ 1 0 0, 0 1 0, 0 0 1, 0.5 0.5 0.5 ] }\n"
      "  coordIndex [ 0 1 2 -1 0 2 3 -1 ]\n"
      "  colorIndex [ 0 3 2 -1 1 2 3 -1 ]\n"
      "} }\n";
  const ReadResult read = read_text(text, MeshFormat::wrl);
  ASSERT_EQ(read.mesh.vertex_count(), 5u);  // vertex 0 twice
  EXPECT_EQ(read.mesh.positions[4], (Vec3f{0, 0, 0}));
  EXPECT_EQ(read.mesh.colors[0], (Color3f{1, 0, 0}));
  EXPECT_EQ(read.mesh.colors[4], (Color3f{0, 1, 0}));
  EXPECT_EQ(read.mesh.colors[2], (Color3f{0, 0, 1}));
  EXPECT_EQ(read.mesh.triangles[0], (Triangle{0, 1, 2}));
  EXPECT_EQ(read.mesh.triangles[1], (Triangle{4, 2, 3}));
}

TEST(VrmlReader, PerFaceColoursBecomeTheirCornersColours) {
  const std::string text =
      "#VRML V2.0 utf8\n"
      "Shape { geometry IndexedFaceSet { colorPerVertex FALSE\n"
      "  coord Coordinate { point [ 0 0 0, 1 0 0, 1 1 0, 0 1 0 ] }\n"
      "  color Color { color [ 1 0 0, 0 0 1 ] }\n"
      "  coordIndex [ 0 1 2 -1 0 2 3 ] } }\n";
  const ReadResult read = read_text(text, MeshFormat::wrl);
  ASSERT_EQ(read.mesh.vertex_count(), 6u);  // 0 and 2 are in both faces
  for (std::uint32_t v : read.mesh.triangles[0]) EXPECT_EQ(read.mesh.colors[v], (Color3f{1, 0, 0}));
  for (std::uint32_t v : read.mesh.triangles[1]) EXPECT_EQ(read.mesh.colors[v], (Color3f{0, 0, 1}));
}

TEST(VrmlReader, AShapeWithoutColoursTakesItsMaterialsBesideOneWithColours) {
  const std::string text =
      "#VRML V2.0 utf8\n"
      "Shape { appearance Appearance { material Material { diffuseColor 0.25 0.5 1 } }\n"
      "  geometry IndexedFaceSet { " +
      kTriangle +
      " } }\n"
      "Shape { geometry IndexedFaceSet { " +
      kTriangle +
      " } }\n"
      "Shape { geometry IndexedFaceSet { color Color { color [ 1 0 0, 1 0 0, 1 0 0 ] } " +
      kTriangle +
      " } }\n"
      "Viewpoint { position 0 0 10 description \"a } in a string\" }\n"
      "ROUTE Clock.fraction_changed TO Mover.set_fraction\n";
  const ReadResult read = read_text(text, MeshFormat::wrl);
  ASSERT_EQ(read.mesh.vertex_count(), 9u);
  EXPECT_EQ(read.mesh.colors[0], (Color3f{0.25f, 0.5f, 1}));
  EXPECT_EQ(read.mesh.colors[3], (Color3f{0.8f, 0.8f, 0.8f}));  // VRML's default diffuse
  EXPECT_EQ(read.mesh.colors[6], (Color3f{1, 0, 0}));
}

TEST(VrmlReader, MalformedFilesNameTheFileAndTheLine) {
  struct Case {
    std::string text;
    std::string fragment;
    std::uint64_t line;
  };
  const std::string shape_start = "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet {\n";
  const Case cases[] = {
      {"#VRML V1.0 ascii\nSeparator { }\n", "VRML 1.0 is not read", 1},
      {"#VRML V2.0 utf16\n", "is not '#VRML V2.0 utf8'", 1},
      {shape_start +
           "coord Coordinate { point [ 0 0 0, 1 0 0, 0 1 0 ] }\ncoordIndex [ 0 1\n3 ]\n} }\n",
       "coordIndex entry 2", 5},
      {shape_start +
           "coord Coordinate { point [ 0 0 0, 1 0 0,\n0 1 ] }\ncoordIndex [ 0 1 2 ] } }\n",
       "not a whole number of triples", 3},
      {shape_start + "coord Coordinate { point [ 0 0 0, 1 0 0,\n0 x 0 ] } } }\n",
       "expected a number, found 'x'", 4},
      {shape_start + "coord Coordinate { point [ 0 0 0, 1 0 0,\n0 1e 0 ] } } }\n",
       "expected a number, found '1e'", 4},
      {"#VRML V2.0 utf8\n\nShape { geometry\n  Box { size 1 1 1 } }\n",
       "geometry 'Box' is not read", 4},
      // A node type of any bytes is named in printable ASCII (found by fuzz_wrl).
      {"#VRML V2.0 utf8\nShape { geometry \xff\xfeSet { } }\n", "geometry '\\xff\\xfeSet'", 2},
      {"#VRML V2.0 utf8\nGroup { children [\n PROTO Thing [ ] { } ] }\n", "PROTO is not read", 3},
      {"#VRML V2.0 utf8\nGroup { children [\n Switch { choice [ ] } ] }\n", "Switch is not read",
       3},
      {"#VRML V2.0 utf8\nTransform { children [\n USE Nothing ] }\n", "USE 'Nothing' names no node",
       3},
      {"#VRML V2.0 utf8\nGroup { children [\n Shape { }\n", "'[' not closed", 2},
      {"#VRML V2.0 utf8\nTransform { translation 1 2\n}\n", "translation needs 3 numbers", 2},
      {"#VRML V2.0 utf8\nWorldInfo { title \"never closed }\n", "string not closed", 2},
      {"#VRML V2.0 utf8\nViewpoint { }\n", "no IndexedFaceSet face", 1},
      {shape_start +
           "color Color { color [ 1 0 0 ] }\ncoord Coordinate { point [ 0 0 0, 1 0 0, 0 1 0 ] }\n"
           "coordIndex [ 0 1 2 ] } }\n",
       "too few for point 1", 3},
  };
  for (const Case& c : cases) {
    const MeshFormatError error =
        expect_format_error([&] { read_text(c.text, MeshFormat::wrl, "part.wrl"); }, c.fragment);
    EXPECT_EQ(error.where().file, "part.wrl") << c.text;
    EXPECT_EQ(error.where().line, c.line) << c.text;
  }
}

TEST(VrmlReader, NestedUsesThatMultiplyTheSceneAreRefused) {
  // Each level holds the one before twice: 2^40 triangles from a few hundred bytes.
  std::string text =
      "#VRML V2.0 utf8\nDEF L0 Shape { geometry IndexedFaceSet { " + kTriangle + " } }\n";
  for (int level = 1; level <= 40; ++level) {
    const std::string before = "L" + std::to_string(level - 1);
    text += "DEF L" + std::to_string(level) + " Group { children [ USE " + before + " USE " +
            before + " ] }\n";
  }
  expect_format_error([&] { read_text(text, MeshFormat::wrl); }, "repeats its nodes");
}

}  // namespace
}  // namespace countershade::testing
