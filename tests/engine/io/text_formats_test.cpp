// OBJ and OFF reading: round trips of generated meshes, the variants real files use (corner
// forms, negative indices, polygons, colours, comments) and counts in stats.

#include <gtest/gtest.h>

#include "engine/io/mesh_reader.h"
#include "support/io_test_support.h"
#include "support/test_meshes.h"

namespace countershade::testing {
namespace {

TEST(ObjReader, RoundTripWithVertexColours) {
  const TriangleMesh mesh = with_colors(make_icosphere(5.0, 2));
  const ReadResult read = read_text(to_obj(mesh), MeshFormat::obj);
  expect_same_mesh(read.mesh, mesh);
  EXPECT_TRUE(read.stats.had_colors);
}

TEST(ObjReader, RoundTripWithoutColours) {
  const TriangleMesh mesh = make_plane(10.0, 4);
  const ReadResult read = read_text(to_obj(mesh), MeshFormat::obj);
  expect_same_mesh(read.mesh, mesh);
  EXPECT_FALSE(read.stats.had_colors);
}

TEST(ObjReader, CornerFormsNegativeIndicesAndPolygons) {
  const std::string data =
      "mtllib scan.mtl\n"
      "# square and a pentagon\n"
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
      "vt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\n"
      "g part\nusemtl stone\ns 1\n"
      "f 1/1/1 2/2/1 3/3/1 4/1/1\n"
      "v 2 0 0\nv 3 1 0\n"
      "f -2//1 -1//1 3//1\n"
      "f 1/1 2/2 5/2\n"
      "l 1 2\n";
  const ReadResult read = read_text(data, MeshFormat::obj);
  const std::vector<Triangle> expected = {{0, 1, 2}, {0, 2, 3}, {4, 5, 2}, {0, 1, 4}};
  EXPECT_EQ(read.mesh.triangles, expected);
  EXPECT_EQ(read.mesh.vertex_count(), 6u);
  EXPECT_EQ(read.stats.polygons_read, 3u);
  EXPECT_EQ(read.stats.triangles_produced, 4u);
}

TEST(ObjReader, ForwardReferencesAreAllowed) {
  const ReadResult read = read_text("f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n", MeshFormat::obj);
  EXPECT_EQ(read.mesh.triangle_count(), 1u);
}

TEST(ObjReader, ColoursIn0To255AreScaled) {
  const ReadResult read =
      read_text("v 0 0 0 255 0 0\nv 1 0 0 0 255 0\nv 0 1 0 0 0 127.5\nf 1 2 3\n", MeshFormat::obj);
  ASSERT_TRUE(read.mesh.has_colors());
  EXPECT_EQ(read.mesh.colors[0], (Color3f{1, 0, 0}));
  EXPECT_FLOAT_EQ(read.mesh.colors[2].b, 0.5f);
}

TEST(ObjReader, ColoursOnOnlySomeVerticesAreDropped) {
  const ReadResult read = read_text("v 0 0 0 1 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", MeshFormat::obj);
  EXPECT_FALSE(read.mesh.has_colors());
}

TEST(ObjReader, WindowsLineEndingsAndBlankLines) {
  const ReadResult read =
      read_text("\r\nv 0 0 0\r\nv 1 0 0\r\n\r\nv 0 1 0\r\nf 1 2 3\r\n", MeshFormat::obj);
  EXPECT_EQ(read.mesh.positions[1], Vec3f(1, 0, 0));
  EXPECT_EQ(read.mesh.triangle_count(), 1u);
}

TEST(OffReader, RoundTrip) {
  const TriangleMesh mesh = make_icosphere(3.0, 2);
  expect_same_mesh(read_text(to_off(mesh), MeshFormat::off).mesh, mesh);
}

TEST(OffReader, CoffRoundTripWithColours) {
  const TriangleMesh mesh = with_colors(make_icosphere(3.0, 1));
  const ReadResult read = read_text(to_off(mesh), MeshFormat::off);
  expect_same_mesh(read.mesh, mesh);
  EXPECT_TRUE(read.stats.had_colors);
}

TEST(OffReader, CommentsCountsOnKeywordLineQuadsAndFaceColours) {
  const std::string data =
      "# leading comment\n"
      "OFF 5 2 0  # counts on the keyword line\n"
      "\n"
      "0 0 0\n1 0 0 # trailing comment\n1 1 0\n0 1 0\n2 0 0\n"
      "4 0 1 2 3 255 0 0\n"
      "3 1 4 2 0.5 0.5 0.5 1\n";
  const ReadResult read = read_text(data, MeshFormat::off);
  const std::vector<Triangle> expected = {{0, 1, 2}, {0, 2, 3}, {1, 4, 2}};
  EXPECT_EQ(read.mesh.triangles, expected);
  EXPECT_FALSE(read.mesh.has_colors());
}

TEST(OffReader, CoffWithRealColoursAndNoff) {
  const ReadResult coff = read_text(
      "COFF\n3 1 0\n0 0 0 1 0.5 0 1\n1 0 0 0 1 0 1\n0 1 0 0 0 1 1\n3 0 1 2\n", MeshFormat::off);
  ASSERT_TRUE(coff.mesh.has_colors());
  EXPECT_EQ(coff.mesh.colors[0], (Color3f{1, 0.5f, 0}));
  const ReadResult noff = read_text(
      "NCOFF\n3 1 0\n0 0 0 0 0 1 255 0 0 255\n1 0 0 0 0 1 0 255 0 255\n"
      "0 1 0 0 0 1 0 0 255 255\n3 0 1 2\n",
      MeshFormat::off);
  ASSERT_TRUE(noff.mesh.has_colors());
  EXPECT_EQ(noff.mesh.colors[1], (Color3f{0, 1, 0}));
  EXPECT_EQ(noff.mesh.positions[1], Vec3f(1, 0, 0));
}

TEST(OffReader, ProbeGivesCounts) {
  const TriangleMesh mesh = make_icosphere(3.0, 1);
  const std::string data = to_off(mesh);
  const MeshHeader header = probe_mesh(bytes_of(data), "x.off");
  EXPECT_EQ(header.format, MeshFormat::off);
  EXPECT_EQ(header.vertex_count, mesh.vertex_count());
  EXPECT_EQ(header.face_count, mesh.triangle_count());
}

}  // namespace
}  // namespace countershade::testing
