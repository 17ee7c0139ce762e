// Robustness sweep: every prefix of small valid files and many seeded byte mutations of them go
// through the in-memory reader. Each must either read or throw MeshFormatError; any other
// exception, a crash or a hang fails (run under ASan/UBSan for out-of-bounds reads).

#include <gtest/gtest.h>

#include <random>

#include "engine/io/mesh_reader.h"
#include "support/io_test_support.h"
#include "support/test_meshes.h"

namespace countershade::testing {
namespace {

struct Sample {
  const char* name;
  MeshFormat format;
  std::string bytes;
};

std::vector<Sample> samples() {
  const TriangleMesh mesh = with_colors(make_icosphere(1.0, 0));
  const std::string strips =
      "ply\nformat binary_big_endian 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
      "property float z\nelement tristrips 1\nproperty list int int vertex_indices\n"
      "end_header\n";
  std::string strip_file = strips;
  for (int i = 0; i < 12; ++i) append(strip_file, static_cast<float>(i % 3), std::endian::big);
  append(strip_file, std::int32_t{5}, std::endian::big);
  for (std::int32_t v : {0, 1, 2, -1, 3}) append(strip_file, v, std::endian::big);
  return {{"ascii.ply", MeshFormat::ply, to_ascii_ply(mesh)},
          {"le.ply", MeshFormat::ply, to_binary_ply(mesh, std::endian::little)},
          {"be.ply", MeshFormat::ply, to_binary_ply(mesh, std::endian::big)},
          {"strips.ply", MeshFormat::ply, strip_file},
          {"mesh.obj", MeshFormat::obj, to_obj(mesh)},
          {"mesh.off", MeshFormat::off, to_off(mesh)},
          {"ascii.stl", MeshFormat::stl, to_ascii_stl(mesh)},
          {"binary.stl", MeshFormat::stl, to_binary_stl(mesh)}};
}

/// Reads and reports anything but success or MeshFormatError as a failure.
void read_must_not_misbehave(std::string_view bytes, const Sample& sample,
                             const std::string& what) {
  try {
    const ReadResult read = read_text(bytes, sample.format, sample.name);
    // Whatever was accepted must be a consistent mesh.
    for (const Triangle& t : read.mesh.triangles) {
      for (std::uint32_t v : t) ASSERT_LT(v, read.mesh.vertex_count()) << what;
    }
    ASSERT_TRUE(read.mesh.colors.empty() || read.mesh.colors.size() == read.mesh.vertex_count());
    for (const Vec3f& p : read.mesh.positions) ASSERT_TRUE(is_finite(p)) << what;
  } catch (const MeshFormatError&) {
  } catch (const std::exception& error) {
    FAIL() << sample.name << " " << what << ": unexpected " << typeid(error).name() << ": "
           << error.what();
  }
}

TEST(CorruptInput, EveryPrefixFailsCleanly) {
  for (const Sample& sample : samples()) {
    for (std::size_t n = 0; n < sample.bytes.size(); ++n) {
      read_must_not_misbehave(std::string_view(sample.bytes).substr(0, n), sample,
                              "prefix " + std::to_string(n));
    }
  }
}

TEST(CorruptInput, SeededByteMutationsFailCleanly) {
  std::mt19937 random(20240611);
  for (const Sample& sample : samples()) {
    for (int round = 0; round < 1500; ++round) {
      std::string bytes = sample.bytes;
      const int edits = 1 + static_cast<int>(random() % 4);
      for (int e = 0; e < edits; ++e) {
        const std::size_t at = random() % bytes.size();
        switch (random() % 3) {
          case 0:
            bytes[at] = static_cast<char>(random());
            break;
          case 1:
            bytes[at] = "0123456789-. \n"[random() % 14];
            break;
          default:
            bytes.erase(at, 1 + random() % 8);
            break;
        }
        if (bytes.empty()) bytes = "x";
      }
      read_must_not_misbehave(bytes, sample, "mutation round " + std::to_string(round));
    }
  }
}

}  // namespace
}  // namespace countershade::testing
