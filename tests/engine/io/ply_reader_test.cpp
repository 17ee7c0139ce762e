// PLY reading: ascii and both binary byte orders, every list count type, skipped elements and
// properties, polygons and the tristrips element of Cyberware/Stanford scans.

#include <gtest/gtest.h>

#include <set>

#include "engine/io/mesh_reader.h"
#include "support/io_test_support.h"
#include "support/test_meshes.h"

namespace countershade::testing {
namespace {

TriangleMesh colored_sphere() {
  return with_colors(make_icosphere(10.0, 2));
}

TEST(PlyReader, AsciiRoundTripKeepsPositionsTrianglesAndColours) {
  const TriangleMesh mesh = colored_sphere();
  const ReadResult read = read_text(to_ascii_ply(mesh), MeshFormat::ply);
  expect_same_mesh(read.mesh, mesh);
  EXPECT_TRUE(read.stats.had_colors);
  EXPECT_EQ(read.stats.polygons_read, mesh.triangle_count());
  EXPECT_EQ(read.stats.triangles_produced, mesh.triangle_count());
}

TEST(PlyReader, BinaryLittleEndianRoundTrip) {
  const TriangleMesh mesh = colored_sphere();
  expect_same_mesh(read_text(to_binary_ply(mesh, std::endian::little), MeshFormat::ply).mesh, mesh);
}

TEST(PlyReader, BinaryBigEndianRoundTrip) {
  const TriangleMesh mesh = colored_sphere();
  expect_same_mesh(read_text(to_binary_ply(mesh, std::endian::big), MeshFormat::ply).mesh, mesh);
}

TEST(PlyReader, WithoutColoursHasNone) {
  const TriangleMesh mesh = make_icosphere(1.0, 1);
  const ReadResult read = read_text(to_binary_ply(mesh, std::endian::little), MeshFormat::ply);
  expect_same_mesh(read.mesh, mesh);
  EXPECT_FALSE(read.stats.had_colors);
}

/// Faces of two triangles with every integer count type and the vertex_index spelling.
class PlyCountTypes : public ::testing::TestWithParam<std::tuple<std::string, std::endian>> {};

TEST_P(PlyCountTypes, ReadsTheSameTriangles) {
  const auto& [count_type, order] = GetParam();
  std::string data = std::string("ply\nformat ") +
                     (order == std::endian::little ? "binary_little_endian" : "binary_big_endian") +
                     " 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                     "property float z\nelement face 2\nproperty list " +
                     count_type + " ushort vertex_index\nend_header\n";
  const float xyz[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  for (const auto& p : xyz) {
    for (float c : p) append(data, c, order);
  }
  const std::uint16_t faces[2][3] = {{0, 1, 2}, {0, 2, 3}};
  for (const auto& f : faces) {
    if (count_type == "char" || count_type == "uchar" || count_type == "int8" ||
        count_type == "uint8") {
      append(data, std::uint8_t{3}, order);
    } else if (count_type == "short" || count_type == "ushort") {
      append(data, std::uint16_t{3}, order);
    } else {
      append(data, std::uint32_t{3}, order);
    }
    for (std::uint16_t v : f) append(data, v, order);
  }
  const ReadResult read = read_text(data, MeshFormat::ply);
  ASSERT_EQ(read.mesh.triangle_count(), 2u);
  EXPECT_EQ(read.mesh.triangles[0], (Triangle{0, 1, 2}));
  EXPECT_EQ(read.mesh.triangles[1], (Triangle{0, 2, 3}));
  EXPECT_EQ(read.mesh.positions[2], Vec3f(1, 1, 0));
}

INSTANTIATE_TEST_SUITE_P(
    AllCountTypes, PlyCountTypes,
    ::testing::Combine(::testing::Values("char", "uchar", "int8", "uint8", "short", "ushort", "int",
                                         "uint", "int32", "uint32"),
                       ::testing::Values(std::endian::little, std::endian::big)));

constexpr const char* kUnknownStuffHeader =
    "element vertex 3\n"
    "property float x\nproperty float y\nproperty float z\n"
    "property list uchar float extra\n"
    "property float confidence\n"
    "element material 2\n"
    "property list int uchar name\n"
    "property double shininess\n"
    "element face 1\n"
    "property uchar flags\n"
    "property list uchar int vertex_indices\n"
    "property list uchar float texcoord\n"
    "end_header\n";

TEST(PlyReader, SkipsUnknownElementsAndPropertiesAscii) {
  const std::string data = std::string("ply\r\nformat ascii 1.0\r\ncomment with CRLF\r\n") +
                           kUnknownStuffHeader +
                           "0 0 0 2 9 9 0.5\n"
                           "1 0 0 0 0.5\n"
                           "0 1 0 1 7 0.5\n"
                           "3 65 66 67 1.5\n"
                           "0 2.5\n"
                           "7 3 0 1 2 6 0 0 1 0 0 1\n";
  const ReadResult read = read_text(data, MeshFormat::ply);
  ASSERT_EQ(read.mesh.vertex_count(), 3u);
  ASSERT_EQ(read.mesh.triangle_count(), 1u);
  EXPECT_EQ(read.mesh.triangles[0], (Triangle{0, 1, 2}));
  EXPECT_EQ(read.mesh.positions[2], Vec3f(0, 1, 0));
}

TEST(PlyReader, SkipsUnknownElementsAndPropertiesBinary) {
  std::string data = std::string("ply\nformat binary_big_endian 1.0\n") + kUnknownStuffHeader;
  const auto be = std::endian::big;
  const float xyz[3][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  for (int i = 0; i < 3; ++i) {
    for (float c : xyz[i]) append(data, c, be);
    append(data, static_cast<std::uint8_t>(i), be);
    for (int k = 0; k < i; ++k) append(data, 9.0f, be);
    append(data, 0.5f, be);
  }
  for (int m = 0; m < 2; ++m) {
    append(data, std::int32_t{2}, be);
    data += "ab";
    append(data, 1.5, be);
  }
  append(data, std::uint8_t{7}, be);
  append(data, std::uint8_t{3}, be);
  for (std::int32_t v : {2, 0, 1}) append(data, v, be);
  append(data, std::uint8_t{2}, be);
  append(data, 0.25f, be);
  append(data, 0.75f, be);
  const ReadResult read = read_text(data, MeshFormat::ply);
  ASSERT_EQ(read.mesh.triangle_count(), 1u);
  EXPECT_EQ(read.mesh.triangles[0], (Triangle{2, 0, 1}));
  EXPECT_EQ(read.mesh.positions[1], Vec3f(1, 0, 0));
}

TEST(PlyReader, PolygonsBecomeFans) {
  const std::string data =
      "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\n"
      "property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n2 1 0\n1 2 0\n0 1 0\n"
      "5 0 1 2 3 4\n"
      "2 0 1\n";
  const ReadResult read = read_text(data, MeshFormat::ply);
  const std::vector<Triangle> expected = {{0, 1, 2}, {0, 2, 3}, {0, 3, 4}};
  EXPECT_EQ(read.mesh.triangles, expected);
  EXPECT_EQ(read.stats.polygons_read, 2u);
  EXPECT_EQ(read.stats.faces_skipped, 1u);
}

TEST(PlyReader, DoubleCoordinatesAndFloatColours) {
  const std::string data =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
      "property double z\nproperty float diffuse_red\nproperty float diffuse_green\n"
      "property float diffuse_blue\nproperty float alpha\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0.5 0 0 1 0.5 0 1\n0 0.25 0 0 1 0.5 1\n0 0 -2e1 0.25 0.5 2 1\n3 0 1 2\n";
  const ReadResult read = read_text(data, MeshFormat::ply);
  EXPECT_EQ(read.mesh.positions[2], Vec3f(0, 0, -20));
  ASSERT_TRUE(read.mesh.has_colors());
  EXPECT_EQ(read.mesh.colors[0], (Color3f{1, 0.5f, 0}));
  EXPECT_EQ(read.mesh.colors[2], (Color3f{0.25f, 0.5f, 1}));  // clamped
}

/// A 2 x 3 grid of vertices, all faces facing +Z:
///   4 - 5
///   | \ |
///   2 - 3
///   | \ |
///   0 - 1
constexpr const char* kGrid = "0 0 0\n1 0 0\n0 1 0\n1 1 0\n0 2 0\n1 2 0\n";

void expect_facing_up(const TriangleMesh& mesh) {
  for (const Triangle& t : mesh.triangles) {
    const Vec3f n = cross(mesh.positions[t[1]] - mesh.positions[t[0]],
                          mesh.positions[t[2]] - mesh.positions[t[0]]);
    EXPECT_GT(n.z, 0.0f) << t[0] << " " << t[1] << " " << t[2];
  }
}

TEST(PlyReader, TristripsWithRestartAlternateWindingAndDropTurns) {
  // One strip over the lower quad, a restart, one over the upper quad; then a strip that is
  // nothing but turns (repeated corners), which must give no triangles.
  const std::string data = std::string(
                               "ply\nformat ascii 1.0\nelement vertex 6\nproperty float x\n"
                               "property float y\nproperty float z\nelement tristrips 2\n"
                               "property list int int vertex_indices\nend_header\n") +
                           kGrid + "9 0 1 2 3 -1 2 3 4 5\n4 0 1 1 2\n";
  const ReadResult read = read_text(data, MeshFormat::ply);
  const std::vector<Triangle> expected = {{0, 1, 2}, {2, 1, 3}, {2, 3, 4}, {4, 3, 5}};
  EXPECT_EQ(read.mesh.triangles, expected);
  expect_facing_up(read.mesh);
  EXPECT_EQ(read.stats.polygons_read, 2u);
  EXPECT_EQ(read.stats.triangles_produced, 4u);
}

TEST(PlyReader, BinaryTristripsOneLongStripWithTurn) {
  // 0 1 2 3 4 5 as one strip: winding alternates through all four triangles.
  std::string data =
      "ply\nformat binary_little_endian 1.0\nelement vertex 6\nproperty float x\n"
      "property float y\nproperty float z\nelement tristrips 1\n"
      "property list int int vertex_indices\nend_header\n";
  const float grid[6][2] = {{0, 0}, {1, 0}, {0, 1}, {1, 1}, {0, 2}, {1, 2}};
  for (const auto& p : grid) {
    append(data, p[0]);
    append(data, p[1]);
    append(data, 0.0f);
  }
  const std::int32_t strip[] = {0, 1, 2, 3, 4, 5};
  append(data, std::int32_t{6});
  for (std::int32_t v : strip) append(data, v);
  const ReadResult read = read_text(data, MeshFormat::ply);
  const std::vector<Triangle> expected = {{0, 1, 2}, {2, 1, 3}, {2, 3, 4}, {4, 3, 5}};
  EXPECT_EQ(read.mesh.triangles, expected);
  expect_facing_up(read.mesh);
}

TEST(PlyReader, ProbeReadsCountsFromTheHeaderOnly) {
  const TriangleMesh mesh = colored_sphere();
  const std::string data = to_binary_ply(mesh, std::endian::big);
  const MeshHeader header = probe_mesh(bytes_of(data), "upload.ply");
  EXPECT_EQ(header.format, MeshFormat::ply);
  EXPECT_TRUE(header.binary);
  EXPECT_EQ(header.vertex_count, mesh.vertex_count());
  EXPECT_EQ(header.face_count, mesh.triangle_count());
}

}  // namespace
}  // namespace countershade::testing
