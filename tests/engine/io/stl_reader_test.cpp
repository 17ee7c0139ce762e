// STL reading: ascii and binary, welding of the per-triangle corners into shared vertices, and
// the binary-versus-ascii decision for binary files whose header starts with "solid".

#include <gtest/gtest.h>

#include <map>

#include "engine/io/mesh_reader.h"
#include "support/io_test_support.h"
#include "support/test_meshes.h"

namespace countershade::testing {
namespace {

/// STL loses the vertex order, so compare triangles through their corner positions.
void expect_same_shape(const TriangleMesh& actual, const TriangleMesh& expected) {
  ASSERT_EQ(actual.triangle_count(), expected.triangle_count());
  for (std::size_t t = 0; t < expected.triangle_count(); ++t) {
    for (int c = 0; c < 3; ++c) {
      ASSERT_EQ(actual.positions[actual.triangles[t][c]],
                expected.positions[expected.triangles[t][c]])
          << "triangle " << t << " corner " << c;
    }
  }
}

TEST(StlReader, BinaryWeldsSharedCorners) {
  const TriangleMesh mesh = make_icosphere(7.0, 3);
  const ReadResult read = read_text(to_binary_stl(mesh), MeshFormat::stl);
  expect_same_shape(read.mesh, mesh);
  // A closed icosphere: every corner is shared, so welding restores the original vertices.
  EXPECT_EQ(read.mesh.vertex_count(), mesh.vertex_count());
  EXPECT_EQ(read.stats.vertices_welded, 3 * mesh.triangle_count() - mesh.vertex_count());
  EXPECT_EQ(read.stats.polygons_read, mesh.triangle_count());
}

TEST(StlReader, AsciiRoundTripWelds) {
  const TriangleMesh mesh = make_plane(10.0, 5);
  const ReadResult read = read_text(to_ascii_stl(mesh), MeshFormat::stl);
  expect_same_shape(read.mesh, mesh);
  EXPECT_EQ(read.mesh.vertex_count(), 36u);
}

TEST(StlReader, HandWrittenBinaryNeedsWelding) {
  // Two triangles of a unit square sharing the diagonal: six corners, four distinct points,
  // one written as -0 to check that it welds with +0.
  const TriangleMesh soup{{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {-0.0f, 0, 0}, {1, 1, 0}, {0, 1, 0}},
                          {{0, 1, 2}, {3, 4, 5}},
                          {}};
  const ReadResult read = read_text(to_binary_stl(soup), MeshFormat::stl);
  EXPECT_EQ(read.mesh.vertex_count(), 4u);
  EXPECT_EQ(read.stats.vertices_welded, 2u);
  EXPECT_EQ(read.mesh.triangles[0][0], read.mesh.triangles[1][0]);
  EXPECT_EQ(read.mesh.triangles[0][2], read.mesh.triangles[1][1]);
}

TEST(StlReader, BinaryWithSolidHeaderIsReadAsBinary) {
  const TriangleMesh mesh = make_icosphere(1.0, 1);
  const std::string data = to_binary_stl(mesh, "solid exported by a CAD tool");
  const ReadResult read = read_text(data, MeshFormat::stl);
  expect_same_shape(read.mesh, mesh);
  ScratchDir dir;
  write_bytes(dir / "cad.stl", data);
  const MeshHeader header = probe_mesh(dir / "cad.stl");
  EXPECT_TRUE(header.binary);
  EXPECT_EQ(header.face_count, mesh.triangle_count());
}

TEST(StlReader, BinaryWithoutExtensionIsRecognisedBySize) {
  const TriangleMesh mesh = make_icosphere(1.0, 1);
  ScratchDir dir;
  write_bytes(dir / "upload", to_binary_stl(mesh));
  const ReadResult read = read_mesh(dir / "upload");
  EXPECT_EQ(read.stats.format, MeshFormat::stl);
  EXPECT_EQ(read.mesh.vertex_count(), mesh.vertex_count());
}

TEST(StlReader, AsciiPolygonLoopsAreFanned) {
  const std::string data =
      "solid quad\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 1 1 0\n"
      "vertex 0 1 0\nendloop\nendfacet\nendsolid quad\nsolid second\nendsolid\n";
  const ReadResult read = read_text(data, MeshFormat::stl);
  EXPECT_EQ(read.mesh.triangle_count(), 2u);
  EXPECT_EQ(read.mesh.vertex_count(), 4u);
}

}  // namespace
}  // namespace countershade::testing
