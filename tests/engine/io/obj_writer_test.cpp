// The OBJ writer read back by a small reader written here (not the engine's obj_reader):
// `v x y z r g b` lines and 1-based `f` lines. Known answers: a tetrahedron with a distinct
// colour per vertex, positions in mm exactly, colours within half an 8-bit step (they are
// written as floats, so in fact exactly).

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "engine/base/errors.h"
#include "engine/io/mesh_writer.h"
#include "support/io_test_support.h"

namespace countershade::testing {
namespace {

struct ObjRead {
  std::vector<Vec3f> positions;
  std::vector<Color3f> colors;
  std::vector<Triangle> triangles;
  std::size_t vertices_without_colour = 0;
};

ObjRead parse_obj(const std::string& text) {
  ObjRead read;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    std::istringstream in(line);
    std::string kind;
    in >> kind;
    if (kind == "v") {
      std::vector<float> values;
      for (float value = 0; in >> value;) values.push_back(value);
      EXPECT_TRUE(values.size() == 3 || values.size() == 6) << line;
      if (values.size() < 3) continue;
      read.positions.push_back({values[0], values[1], values[2]});
      if (values.size() == 6) {
        read.colors.push_back({values[3], values[4], values[5]});
      } else {
        ++read.vertices_without_colour;
      }
    } else if (kind == "f") {
      Triangle t{};
      for (std::uint32_t& v : t) {
        long index = 0;
        in >> index;
        EXPECT_GE(index, 1) << line;
        v = static_cast<std::uint32_t>(index - 1);
      }
      EXPECT_TRUE(in) << line;
      read.triangles.push_back(t);
    } else {
      EXPECT_TRUE(kind.empty() || kind[0] == '#') << "unexpected line: " << line;
    }
  }
  return read;
}

TriangleMesh tetrahedron() {
  TriangleMesh mesh;
  mesh.positions = {{0, 0, 0}, {40.5f, 0, 0}, {0, 25.25f, 0}, {0, 0, 12.125f}};
  mesh.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return mesh;
}

TEST(ObjWriter, TetrahedronReadsBackWithItsVertexColours) {
  ScratchDir dir;
  const TriangleMesh mesh = tetrahedron();
  const std::vector<Color3f> colors = {
      {0.9f, 0.1f, 0.1f}, {0.1f, 0.8f, 0.2f}, {0.15f, 0.2f, 0.95f}, {0.5f, 0.33f, 0.71f}};
  write_obj(dir / "t.obj", mesh, colors);
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"t.obj"});
  const ObjRead read = parse_obj(read_bytes(dir / "t.obj"));
  ASSERT_EQ(read.positions.size(), 4u);
  EXPECT_EQ(read.vertices_without_colour, 0u);
  ASSERT_EQ(read.colors.size(), 4u);
  ASSERT_EQ(read.triangles, mesh.triangles);
  for (std::size_t v = 0; v < 4; ++v) {
    EXPECT_EQ(read.positions[v], mesh.positions[v]) << v;
    EXPECT_NEAR(read.colors[v].r, colors[v].r, 0.5 / 255) << v;
    EXPECT_NEAR(read.colors[v].g, colors[v].g, 0.5 / 255) << v;
    EXPECT_NEAR(read.colors[v].b, colors[v].b, 0.5 / 255) << v;
  }
  // Each triangle's corners, as a consumer colours them: its vertices' colours.
  for (const Triangle& t : read.triangles)
    for (std::uint32_t v : t) EXPECT_EQ(read.colors[v], colors[v]);
}

TEST(ObjWriter, ClampsColoursAndRefusesBadInputWritingNothing) {
  ScratchDir dir;
  const TriangleMesh mesh = tetrahedron();
  write_obj(dir / "c.obj", mesh, std::vector<Color3f>(4, Color3f{2.0f, -1.0f, std::nanf("")}));
  const ObjRead read = parse_obj(read_bytes(dir / "c.obj"));
  ASSERT_EQ(read.colors.size(), 4u);
  EXPECT_EQ(read.colors[0], (Color3f{1, 0, 0}));

  ScratchDir empty;
  EXPECT_THROW(write_obj(empty / "x.obj", mesh, {}), std::invalid_argument);
  EXPECT_THROW(write_obj(empty / "missing" / "x.obj", mesh, std::vector<Color3f>(4)), IoError);
  EXPECT_TRUE(empty.entries().empty());
}

}  // namespace
}  // namespace countershade::testing
