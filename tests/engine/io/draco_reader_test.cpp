// Draco reading: a mesh encoded by libdraco's own encoder inside the test, with and without
// per-vertex colours, decoded back with connectivity.

#include <draco/compression/encode.h>
#include <draco/mesh/triangle_soup_mesh_builder.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <map>

#include "engine/io/mesh_reader.h"
#include "support/io_test_support.h"
#include "support/test_meshes.h"

namespace countershade::testing {
namespace {

std::string encode_with_draco(const TriangleMesh& mesh) {
  draco::TriangleSoupMeshBuilder builder;
  builder.Start(static_cast<int>(mesh.triangle_count()));
  const int position =
      builder.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
  const int colour = mesh.has_colors() ? builder.AddAttribute(draco::GeometryAttribute::COLOR, 3,
                                                              draco::DT_UINT8, true)
                                       : -1;
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t) {
    const Triangle& tri = mesh.triangles[t];
    const draco::FaceIndex face(static_cast<std::uint32_t>(t));
    builder.SetAttributeValuesForFace(position, face, &mesh.positions[tri[0]],
                                      &mesh.positions[tri[1]], &mesh.positions[tri[2]]);
    if (colour >= 0) {
      std::uint8_t rgb[3][3];
      for (int c = 0; c < 3; ++c) {
        const Color3f& col = mesh.colors[tri[c]];
        rgb[c][0] = byte_of(col.r);
        rgb[c][1] = byte_of(col.g);
        rgb[c][2] = byte_of(col.b);
      }
      builder.SetAttributeValuesForFace(colour, face, rgb[0], rgb[1], rgb[2]);
    }
  }
  const std::unique_ptr<draco::Mesh> draco_mesh = builder.Finalize();
  EXPECT_TRUE(draco_mesh);
  draco::Encoder encoder;
  encoder.SetSpeedOptions(5, 5);
  draco::EncoderBuffer buffer;
  const draco::Status status = encoder.EncodeMeshToBuffer(*draco_mesh, &buffer);
  EXPECT_TRUE(status.ok()) << status.error_msg_string();
  return std::string(buffer.data(), buffer.size());
}

/// Draco reorders vertices and faces: compare the sets of triangles by corner positions, with
/// each triangle rotated to start at its smallest corner (orientation is kept).
using Corners = std::array<std::array<float, 3>, 3>;
std::map<Corners, Color3f> triangles_by_position(const TriangleMesh& mesh) {
  std::map<Corners, Color3f> result;
  for (const Triangle& t : mesh.triangles) {
    Corners corners;
    for (int c = 0; c < 3; ++c) {
      const Vec3f& p = mesh.positions[t[c]];
      corners[c] = {p.x, p.y, p.z};
    }
    const auto first = std::min_element(corners.begin(), corners.end()) - corners.begin();
    std::rotate(corners.begin(), corners.begin() + first, corners.end());
    result[corners] = mesh.has_colors() ? mesh.colors[t[0]] : Color3f{};
  }
  return result;
}

TEST(DracoReader, DecodesWhatDracosEncoderWrote) {
  const TriangleMesh mesh = make_icosphere(4.0, 3);
  const std::string data = encode_with_draco(mesh);
  ASSERT_TRUE(sniff_format(bytes_of(data)) == MeshFormat::drc);
  const ReadResult read = read_text(data, MeshFormat::drc);
  EXPECT_EQ(read.stats.format, MeshFormat::drc);
  EXPECT_EQ(read.mesh.triangle_count(), mesh.triangle_count());
  // Positions are shared again (connectivity), not one copy per corner.
  EXPECT_EQ(read.mesh.vertex_count(), mesh.vertex_count());
  const auto expected = triangles_by_position(mesh);
  const auto actual = triangles_by_position(read.mesh);
  EXPECT_EQ(actual.size(), expected.size());
  for (const auto& [corners, colour] : expected) EXPECT_TRUE(actual.count(corners));
}

TEST(DracoReader, ReadsPerVertexColours) {
  const TriangleMesh mesh = with_colors(make_icosphere(4.0, 2));
  ScratchDir dir;
  write_bytes(dir / "scan.drc", encode_with_draco(mesh));
  const ReadResult read = read_mesh(dir / "scan.drc");
  ASSERT_TRUE(read.mesh.has_colors());
  EXPECT_TRUE(read.stats.had_colors);
  for (std::size_t v = 0; v < read.mesh.vertex_count(); ++v) {
    const std::size_t original = nearest_vertex(mesh, read.mesh.positions[v]);
    ASSERT_EQ(mesh.positions[original], read.mesh.positions[v]);
    EXPECT_NEAR(read.mesh.colors[v].g, mesh.colors[original].g, 0.5 / 255);
  }
  EXPECT_EQ(probe_mesh(dir / "scan.drc").format, MeshFormat::drc);
}

TEST(DracoReader, RejectsGarbageAfterTheMagic) {
  expect_format_error([] { read_text("DRACO\x02\x02\x01\x01garbage", MeshFormat::drc); }, "Draco");
}

// Headers that declare more than their bytes can hold are refused before libdraco allocates
// for them (found by tests/fuzz/fuzz_drc: the first case made libdraco allocate 400 MB and spend
// half a minute). Each must fail in well under a second.

/// The encoding of `mesh` with its edgebreaker face count replaced by `faces` (the rest of the
/// stream is left as it was: the check runs before any of it is decoded).
std::string with_declared_faces(const std::string& encoded, std::uint32_t faces) {
  // Bitstream 2.2 without metadata: 11-byte header, traversal type, varint vertices, varint
  // faces.
  EXPECT_EQ(encoded[5], 2);
  EXPECT_EQ(encoded[6], 2);
  EXPECT_EQ(encoded[8], 1) << "expected edgebreaker";
  std::size_t at = 12;
  while (static_cast<unsigned char>(encoded[at]) & 0x80) ++at;  // vertices
  const std::size_t faces_at = ++at;
  while (static_cast<unsigned char>(encoded[at]) & 0x80) ++at;
  std::string varint;
  for (std::uint32_t v = faces;; v >>= 7) {
    varint += static_cast<char>((v & 0x7f) | (v >= 0x80 ? 0x80 : 0));
    if (v < 0x80) break;
  }
  return encoded.substr(0, faces_at) + varint + encoded.substr(at + 1);
}

TEST(DracoReader, RefusesMoreFacesThanTheBytesCanHoldBeforeDecoding) {
  const std::string encoded = encode_with_draco(make_icosphere(1.0, 1));
  ASSERT_EQ(read_text(encoded, MeshFormat::drc).mesh.triangle_count(), 80u);
  const auto start = std::chrono::steady_clock::now();
  expect_format_error([&] { read_text(with_declared_faces(encoded, 1u << 28), MeshFormat::drc); },
                      "Draco header declares 268435456 faces");
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(1));
}

TEST(DracoReader, RefusesTheLegacyHeaderTheFuzzerFound) {
  // Bitstream 1.1, edgebreaker, raw uint32 counts of 0x01010101 over 74 bytes.
  const unsigned char found[] = {
      0x44, 0x52, 0x41, 0x43, 0x4f, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x06, 0x01, 0x01,
      0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01,
      0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x0a, 0x01, 0x01, 0x01,
      0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x06, 0x06, 0x06, 0x06, 0x06, 0x06, 0x06,
      0x06, 0x06, 0x06, 0x06, 0x06, 0xff, 0x7d, 0x69, 0xff, 0xff, 0x06, 0x06, 0x06, 0x06};
  const auto start = std::chrono::steady_clock::now();
  expect_format_error(
      [&] {
        read_text(std::string(reinterpret_cast<const char*>(found), sizeof found), MeshFormat::drc);
      },
      "declares 16843009 faces");
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(1));
}

TEST(DracoReader, RefusesMetadataThatDeclaresMoreThanTheFileHolds) {
  // Bitstream 2.2, mesh, edgebreaker, metadata flag; no attribute metadata; the file's
  // metadata has one entry "k" whose varint size is 2^32 - 1.
  const std::string huge_entry = std::string("DRACO\x02\x02\x01\x01\x00\x80", 11) +
                                 std::string("\x00\x01\x01k\xff\xff\xff\xff\x0f", 9);
  expect_format_error([&] { read_text(huge_entry, MeshFormat::drc); },
                      "metadata entry declares 4294967295 bytes");
  // Sub-metadata nested 1000 deep (libdraco decodes it by recursion).
  std::string nested = std::string("DRACO\x02\x02\x01\x01\x00\x80", 11) + '\x00';
  for (int level = 0; level < 1000; ++level) nested += std::string("\x00\x01\x01s", 4);
  expect_format_error([&] { read_text(nested, MeshFormat::drc); },
                      "metadata nested deeper than 32 levels");
}

// A float colour attribute holding NaN passed through std::clamp into the mesh (found by
// tests/fuzz/fuzz_drc); it is refused, as the PLY reader refuses non-finite colours.
/// A Draco icosphere with a 3-component colour attribute of `type`, `colour` on every corner
/// but the first of face 3, which gets `odd` (stored as is: sequential, not quantised).
std::string coloured_icosphere_drc(draco::DataType type, const void* colour, const void* odd) {
  const TriangleMesh mesh = make_icosphere(1.0, 0);
  draco::TriangleSoupMeshBuilder builder;
  builder.Start(static_cast<int>(mesh.triangle_count()));
  const int position =
      builder.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
  const int colours = builder.AddAttribute(draco::GeometryAttribute::COLOR, 3, type);
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t) {
    const Triangle& tri = mesh.triangles[t];
    const draco::FaceIndex face(static_cast<std::uint32_t>(t));
    builder.SetAttributeValuesForFace(position, face, &mesh.positions[tri[0]],
                                      &mesh.positions[tri[1]], &mesh.positions[tri[2]]);
    builder.SetAttributeValuesForFace(colours, face, t == 3 ? odd : colour, colour, colour);
  }
  const std::unique_ptr<draco::Mesh> draco_mesh = builder.Finalize();
  EXPECT_TRUE(draco_mesh);
  if (!draco_mesh) return {};
  draco::Encoder encoder;
  encoder.SetSpeedOptions(10, 10);
  draco::EncoderBuffer buffer;
  EXPECT_TRUE(encoder.EncodeMeshToBuffer(*draco_mesh, &buffer).ok());
  return std::string(buffer.data(), buffer.size());
}

TEST(DracoReader, RefusesBooleanPositionsBeforeConverting) {
  // libdraco would load the byte 58 as a bool (undefined behaviour; found by fuzz_drc, now
  // tests/fuzz/corpus/drc/regress_bool_position.drc).
  const TriangleMesh mesh = make_icosphere(1.0, 0);
  draco::TriangleSoupMeshBuilder builder;
  builder.Start(static_cast<int>(mesh.triangle_count()));
  const int position = builder.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_BOOL);
  const std::uint8_t corner[3] = {1, 0, 1}, odd[3] = {58, 0, 1};
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t) {
    builder.SetAttributeValuesForFace(position, draco::FaceIndex(static_cast<std::uint32_t>(t)),
                                      t == 2 ? odd : corner, corner, corner);
  }
  const std::unique_ptr<draco::Mesh> draco_mesh = builder.Finalize();
  ASSERT_TRUE(draco_mesh);
  draco::Encoder encoder;
  encoder.SetSpeedOptions(10, 10);
  draco::EncoderBuffer buffer;
  ASSERT_TRUE(encoder.EncodeMeshToBuffer(*draco_mesh, &buffer).ok());
  expect_format_error(
      [&] { read_text(std::string(buffer.data(), buffer.size()), MeshFormat::drc); },
      "position attribute has data type");
}

TEST(DracoReader, RefusesNonFiniteColours) {
  const float grey[3] = {0.5f, 0.5f, 0.5f};
  const float nan[3] = {std::nanf(""), 0.5f, 0.5f};
  const std::string drc = coloured_icosphere_drc(draco::DT_FLOAT32, grey, nan);
  expect_format_error([&] { read_text(drc, MeshFormat::drc); }, "has a non-finite colour");
}

TEST(DracoReader, RefusesBooleanAndSignedColoursBeforeConverting) {
  // libdraco would load the byte 197 as a bool (undefined behaviour; found by fuzz_drc).
  const std::uint8_t bools[3] = {1, 0, 1};
  const std::uint8_t odd[3] = {197, 0, 1};
  expect_format_error(
      [&] { read_text(coloured_icosphere_drc(draco::DT_BOOL, bools, odd), MeshFormat::drc); },
      "colour attribute has data type");
  const std::int16_t signed_grey[3] = {100, 100, 100};
  expect_format_error(
      [&] {
        read_text(coloured_icosphere_drc(draco::DT_INT16, signed_grey, signed_grey),
                  MeshFormat::drc);
      },
      "colour attribute has data type");
  // Unsigned 16-bit colours still read, scaled to [0, 1].
  const std::uint16_t white[3] = {65535, 65535, 65535};
  const ReadResult read =
      read_text(coloured_icosphere_drc(draco::DT_UINT16, white, white), MeshFormat::drc);
  ASSERT_TRUE(read.mesh.has_colors());
  EXPECT_NEAR(read.mesh.colors[0].r, 1.0f, 1e-6f);
}

}  // namespace
}  // namespace countershade::testing
