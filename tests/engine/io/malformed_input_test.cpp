// Malformed inputs: each gives a MeshFormatError with a clear message and the line (text) or
// byte offset (binary) of the fault; none crashes, hangs or allocates from an untrusted count.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>

#include "engine/io/mesh_reader.h"
#include "support/io_test_support.h"
#include "support/test_meshes.h"

// Records the largest single allocation while a test watches, to prove that a lying header
// does not drive a huge reservation. Replacing the global operator new is allowed in exactly
// one translation unit of a program; this is it for io_tests. GCC 12 flags the malloc/free
// pair inside the replacements themselves as mismatched, which they are by design.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
namespace {
std::atomic<bool> g_watch_allocations{false};
std::atomic<std::size_t> g_largest_allocation{0};
}  // namespace

void* operator new(std::size_t size) {
  if (g_watch_allocations.load(std::memory_order_relaxed)) {
    std::size_t seen = g_largest_allocation.load(std::memory_order_relaxed);
    while (size > seen && !g_largest_allocation.compare_exchange_weak(seen, size)) {
    }
  }
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}

namespace countershade::testing {
namespace {

/// Largest allocation made while running fn (fn's exception, if any, is swallowed).
std::size_t largest_allocation_during(const std::function<void()>& fn) {
  g_largest_allocation = 0;
  g_watch_allocations = true;
  try {
    fn();
  } catch (...) {
  }
  g_watch_allocations = false;
  return g_largest_allocation;
}

constexpr const char* kTriangleHeader =
    "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
    "element face 1\nproperty list uchar int vertex_indices\nend_header\n";

std::string small_binary_ply() {
  return to_binary_ply(make_icosphere(1.0, 1), std::endian::little);
}

TEST(MalformedInput, TruncatedBinaryPlyNamesTheByteOffset) {
  const std::string full = small_binary_ply();
  const std::size_t body = full.find("end_header\n") + 11;
  // Cut inside the vertex records: the size check of the header already refuses it.
  const auto in_vertices = expect_format_error(
      [&] { read_text(full.substr(0, body + 100), MeshFormat::ply, "cut.ply"); }, "truncated");
  EXPECT_TRUE(in_vertices.where().line.has_value());
  // Cut inside the last face: the face lists are variable, so the body read finds it.
  const auto in_faces = expect_format_error(
      [&] { read_text(full.substr(0, full.size() - 5), MeshFormat::ply, "cut.ply"); }, "truncated");
  ASSERT_TRUE(in_faces.where().offset.has_value());
  EXPECT_GE(*in_faces.where().offset, full.size() - 13);
  EXPECT_LT(*in_faces.where().offset, full.size() - 5);
  EXPECT_NE(std::string(in_faces.what()).find("cut.ply: byte "), std::string::npos);
  EXPECT_NE(std::string(in_faces.what()).find("'face' 79"), std::string::npos) << in_faces.what();
}

TEST(MalformedInput, HeaderClaimingTwoToThe31VerticesFailsFastWithoutAllocating) {
  for (const char* format : {"binary_little_endian", "ascii"}) {
    const std::string data = std::string("ply\nformat ") + format +
                             " 1.0\nelement vertex 2147483648\nproperty float x\n"
                             "property float y\nproperty float z\nelement face 1\n"
                             "property list uchar int vertex_indices\nend_header\n" +
                             std::string(64, '\0');
    const auto start = std::chrono::steady_clock::now();
    const std::size_t largest = largest_allocation_during([&] {
      const auto error = expect_format_error([&] { read_text(data, MeshFormat::ply, "huge.ply"); },
                                             "header declares 2147483648 'vertex' elements");
      EXPECT_EQ(error.where().line, 3u);
    });
    EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(100));
    EXPECT_LT(largest, std::size_t{1} << 16) << format;
  }
}

TEST(MalformedInput, HugeCountsInOtherFormatsAreRefusedBeforeAllocating) {
  const std::string off = "OFF\n2147483648 2147483648 0\n0 0 0\n";
  std::string stl(80, ' ');
  append(stl, std::uint32_t{0x80000000});
  stl += std::string(50, '\0');
  const std::string faces = std::string("ply\nformat binary_little_endian 1.0\n") +
                            "element vertex 3\nproperty float x\nproperty float y\n"
                            "property float z\nelement face 4000000000\n"
                            "property list uchar int vertex_indices\nend_header\n" +
                            std::string(36 + 13, '\0');
  const std::size_t largest = largest_allocation_during([&] {
    expect_format_error([&] { read_text(off, MeshFormat::off); }, "more than the remaining");
    expect_format_error([&] { read_text(stl, MeshFormat::stl); }, "declares 2147483648 triangles");
    expect_format_error([&] { read_text(faces, MeshFormat::ply); },
                        "header declares 4000000000 'face'");
  });
  EXPECT_LT(largest, std::size_t{1} << 16);
}

TEST(MalformedInput, FaceIndexOutOfRange) {
  const std::string ply =
      std::string("ply\nformat ascii 1.0\n") + kTriangleHeader + "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n";
  const auto ascii = expect_format_error([&] { read_text(ply, MeshFormat::ply); },
                                         "vertex index 3 is out of range (3 vertices)");
  EXPECT_EQ(ascii.where().line, 13u);

  std::string binary = std::string("ply\nformat binary_little_endian 1.0\n") + kTriangleHeader;
  const std::size_t body = binary.size();
  for (int i = 0; i < 9; ++i) append(binary, 0.0f);
  append(binary, std::uint8_t{3});
  for (std::int32_t v : {0, -5, 1}) append(binary, v);
  const auto bin = expect_format_error([&] { read_text(binary, MeshFormat::ply); },
                                       "vertex index -5 is out of range");
  EXPECT_EQ(bin.where().offset, body + 36 + 1 + 4);

  const auto obj = expect_format_error(
      [&] { read_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 3\nf 1 2 4\n", MeshFormat::obj); },
      "vertex index 4 is out of range (3 vertices)");
  EXPECT_EQ(obj.where().line, 6u);
  expect_format_error([&] { read_text("v 0 0 0\nf 1 -2 1\n", MeshFormat::obj); },
                      "reaches before the first vertex");
  expect_format_error([&] { read_text("v 0 0 0\nf 0 1 1\n", MeshFormat::obj); },
                      "OBJ indices start at 1");

  const auto off = expect_format_error(
      [&] { read_text("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", MeshFormat::off); },
      "vertex index 7 is out of range");
  EXPECT_EQ(off.where().line, 6u);
}

TEST(MalformedInput, NonFiniteCoordinates) {
  const std::string ply =
      std::string("ply\nformat ascii 1.0\n") + kTriangleHeader + "0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n";
  EXPECT_EQ(
      expect_format_error([&] { read_text(ply, MeshFormat::ply); }, "not a finite").where().line,
      11u);

  std::string binary = std::string("ply\nformat binary_big_endian 1.0\n") + kTriangleHeader;
  const std::size_t body = binary.size();
  for (int i = 0; i < 9; ++i) {
    append(binary, i == 5 ? std::numeric_limits<float>::infinity() : 0.0f, std::endian::big);
  }
  append(binary, std::uint8_t{3});
  for (std::int32_t v : {0, 1, 2}) append(binary, v, std::endian::big);
  EXPECT_EQ(
      expect_format_error([&] { read_text(binary, MeshFormat::ply); }, "'vertex' 1").where().offset,
      body + 20);

  EXPECT_EQ(expect_format_error(
                [] { read_text("v 0 0 0\nv NaN 0 0\nv 0 1 0\nf 1 2 3\n", MeshFormat::obj); },
                "not a finite float")
                .where()
                .line,
            2u);
  expect_format_error(
      [] { read_text("OFF\n3 1 0\n0 0 0\n1 0 inf\n0 1 0\n3 0 1 2\n", MeshFormat::off); },
      "not a finite float");
  expect_format_error([] { read_text("v 0 0 1e39\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", MeshFormat::obj); },
                      "not a finite float");

  TriangleMesh mesh = make_icosphere(1.0, 0);
  mesh.positions[3].y = std::nanf("");
  expect_format_error([&] { read_text(to_binary_stl(mesh), MeshFormat::stl); },
                      "non-finite coordinate");
}

TEST(MalformedInput, EmptyFile) {
  ScratchDir dir;
  write_bytes(dir / "empty.ply", "");
  const auto error = expect_format_error([&] { read_mesh(dir / "empty.ply"); }, "empty file");
  EXPECT_EQ(error.where().offset, 0u);
  expect_format_error([&] { probe_mesh(dir / "empty.ply"); }, "empty file");
  for (MeshFormat format :
       {MeshFormat::ply, MeshFormat::obj, MeshFormat::off, MeshFormat::stl, MeshFormat::drc}) {
    expect_format_error([&] { read_text("", format); }, "empty file");
  }
}

TEST(MalformedInput, PlainTextIsNoMesh) {
  const std::string text = "Dear visitor,\nthis file is a letter, not a mesh.\n";
  ScratchDir dir;
  write_bytes(dir / "letter.txt", text);
  expect_format_error([&] { read_mesh(dir / "letter.txt"); }, "not a mesh format");
  expect_format_error([&] { probe_mesh(dir / "letter.txt"); }, "not a mesh format");
  write_bytes(dir / "letter.obj", text);
  expect_format_error([&] { read_mesh(dir / "letter.obj"); }, "no vertices");
  expect_format_error([&] { probe_mesh(dir / "letter.obj"); }, "no OBJ statements");
  expect_format_error([&] { read_text(text, MeshFormat::ply); }, "first line must be 'ply'");
  expect_format_error([&] { read_text(text, MeshFormat::off); }, "counts");
  expect_format_error([&] { read_text(text, MeshFormat::stl); }, "binary STL");
  expect_format_error([&] { read_text(text, MeshFormat::drc); }, "not a Draco file");
}

TEST(MalformedInput, TruncatedBinaryStl) {
  const std::string full = to_binary_stl(make_icosphere(1.0, 1));
  const auto error = expect_format_error(
      [&] { read_text(full.substr(0, full.size() - 7), MeshFormat::stl); },
      "declares 80 triangles (4084 bytes) but the file has 4077 bytes (truncated)");
  EXPECT_EQ(error.where().offset, 80u);
  expect_format_error([&] { read_text(full.substr(0, 50), MeshFormat::stl); }, "84-byte header");
}

TEST(MalformedInput, PlyHeaderFaults) {
  const auto ply = [](std::string_view header) {
    return read_text("ply\nformat ascii 1.0\n" + std::string(header), MeshFormat::ply);
  };
  expect_format_error([&] { ply("element vertex 3\nproperty float x\n"); },
                      "header has no end_header line");
  expect_format_error([&] { ply("property float x\nend_header\n"); },
                      "property declared before any element");
  expect_format_error([&] { ply("element vertex 1\nproperty quaternion x\nend_header\n"); },
                      "unknown property type 'quaternion'");
  expect_format_error([&] { ply("element vertex -1\nend_header\n"); }, "element count '-1'");
  expect_format_error([&] { ply("element vertex 1\nproperty float x\nend_header\n0\n"); },
                      "no scalar property 'y'");
  expect_format_error([&] { ply("elephant 3\nend_header\n"); }, "unknown header line");
  expect_format_error(
      [] { read_text("ply\nformat binary_middle_endian 1.0\nend_header\n", MeshFormat::ply); },
      "unknown PLY format");
  expect_format_error([] { read_text("ply\nelement vertex 0\nend_header\n", MeshFormat::ply); },
                      "no format line");
  expect_format_error(
      [&] {
        ply("element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
            "element face 1\nproperty list float int vertex_indices\nend_header\n");
      },
      "not an integer type");
  expect_format_error(
      [&] {
        ply("element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
            "end_header\n0 0 0\n1 0 0\n0 1 0\n");
      },
      "no faces");
  expect_format_error(
      [&] {
        ply("element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
            "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
            "0 0 0\n1 0 0\n0 1 x\n3 0 1 2\n");
      },
      "expected a number, found 'x'");
  expect_format_error(
      [&] {
        ply("element vertex 3\nproperty uchar x\nproperty float y\nproperty float z\n"
            "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
            "0 0 0\n300 0 0\n0 1 0\n3 0 1 2\n");
      },
      "out of its type's range");
}

TEST(MalformedInput, ListsThatRunPastTheEnd) {
  std::string binary = std::string("ply\nformat binary_little_endian 1.0\n") +
                       "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                       "element face 1\nproperty list int int vertex_indices\nend_header\n";
  for (int i = 0; i < 9; ++i) append(binary, 0.0f);
  append(binary, std::int32_t{1000000000});
  append(binary, std::int32_t{0});
  expect_format_error([&] { read_text(binary, MeshFormat::ply); }, "runs past the end");
  binary.resize(binary.size() - 8);
  append(binary, std::int32_t{-3});
  append(binary, std::int32_t{0});
  expect_format_error([&] { read_text(binary, MeshFormat::ply); }, "negative list length");
}

TEST(MalformedInput, StlAndOffStructure) {
  expect_format_error(
      [] { read_text("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n", MeshFormat::stl); },
      "file ends inside a facet");
  expect_format_error([] { read_text("solid x\nvertex 0 0 0\nendsolid\n", MeshFormat::stl); },
                      "'vertex' outside 'outer loop'");
  expect_format_error([] { read_text("solid x\nendsolid x\n", MeshFormat::stl); },
                      "without facets");
  expect_format_error([] { read_text("OFF\n4 1 0\n0 0 0\n1 0 0\n0 1 0\n", MeshFormat::off); },
                      "more than the remaining");
  expect_format_error(
      [] { read_text("OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n\n\n\n\n\n\n", MeshFormat::off); },
      "file ends before face 1");
  expect_format_error([] { read_text("OFF BINARY\n3 1 0\n", MeshFormat::off); },
                      "binary OFF is not supported");
  expect_format_error(
      [] { read_text("OFF\n3 1 0\n0 0\n1 0 0\n0 1 0\n3 0 1 2\n", MeshFormat::off); }, "too few");
}

TEST(MalformedInput, MessagesOfGarbageStayShort) {
  const std::string garbage = "ply\nformat ascii 1.0\n" + std::string(100000, 'z') + "\n";
  try {
    read_text(garbage, MeshFormat::ply);
    FAIL();
  } catch (const MeshFormatError& error) {
    EXPECT_LT(std::string(error.what()).size(), 200u);
  }
}

// Bytes outside printable ASCII in a bad token, an element name or a property name are written
// as \xNN: the message stays valid UTF-8 (ASCII, in fact), which the server's JSON replies
// require; the raw bytes once made nlohmann::json::dump() throw. Found by tests/fuzz.
TEST(MalformedInput, MessagesEscapeBytesThatAreNotPrintableAscii) {
  const auto ascii_only = [](const MeshFormatError& error) {
    const std::string message = error.what();
    for (char c : message) {
      EXPECT_LT(static_cast<unsigned char>(c), 0x80) << message;
    }
  };
  struct Case {
    std::string data;
    MeshFormat format;
    const char* fragment;
  };
  const Case cases[] = {
      {"ply\nformat ascii 1.0\n\xff\xfe"
       "erty x\n",
       MeshFormat::ply, "'\\xff\\xfeerty'"},
      {"ply\nformat ascii 1.0\nelement \xc3( 100\nproperty float a\nend_header\n1\n",
       MeshFormat::ply, "100 '\\xc3(' elements"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
       "property float z\nelement e\xe9 1\nproperty list uchar int l\xe9\nend_header\n"
       "0 0 0\n9 1\n",
       MeshFormat::ply, "property 'l\\xe9' runs past"},
      {"v 1 2 \xd9\n", MeshFormat::obj, "found '\\xd9'"},
      {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 \xa2\n", MeshFormat::off, "index '\\xa2'"},
      {"solid x\n  \xe0\xd7\x01\nendsolid\n", MeshFormat::stl, "'\\xe0\\xd7\\x01'"},
  };
  for (const Case& c : cases) {
    ascii_only(expect_format_error([&] { read_text(c.data, c.format); }, c.fragment));
  }
}

}  // namespace
}  // namespace countershade::testing
