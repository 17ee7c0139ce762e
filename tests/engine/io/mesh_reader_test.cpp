// The reader's front door: format recognition by content and extension, header probes, the
// shared sample scan, progress reporting and cancellation on a large file.

#include <gtest/gtest.h>

#include <chrono>
#include <stop_token>

#include "engine/base/errors.h"
#include "engine/io/mesh_reader.h"
#include "support/io_test_support.h"
#include "support/test_meshes.h"

namespace countershade::testing {
namespace {

TEST(MeshReader, FormatFromExtensionIgnoresCase) {
  EXPECT_EQ(format_from_extension("scan.PLY"), MeshFormat::ply);
  EXPECT_EQ(format_from_extension("/a/b/bunny.obj"), MeshFormat::obj);
  EXPECT_EQ(format_from_extension("x.Off"), MeshFormat::off);
  EXPECT_EQ(format_from_extension("part.stl"), MeshFormat::stl);
  EXPECT_EQ(format_from_extension("c.drc"), MeshFormat::drc);
  EXPECT_EQ(format_from_extension("box.GLTF"), MeshFormat::gltf);
  EXPECT_EQ(format_from_extension("box.glb"), MeshFormat::glb);
  EXPECT_EQ(format_from_extension("notes.txt"), std::nullopt);
  EXPECT_EQ(format_from_extension("ply"), std::nullopt);
}

TEST(MeshReader, SniffsFormatsFromTheirFirstBytes) {
  EXPECT_EQ(sniff_format(bytes_of("ply\r\nformat ascii 1.0\n")), MeshFormat::ply);
  EXPECT_EQ(sniff_format(bytes_of("DRACO\x02\x02")), MeshFormat::drc);
  EXPECT_EQ(sniff_format(bytes_of("glTF\x02")), MeshFormat::glb);  // GLB's magic, version 2
  EXPECT_EQ(sniff_format(bytes_of("  solid part\n facet normal")), MeshFormat::stl);
  EXPECT_EQ(sniff_format(bytes_of("# exported\nCOFF\n3 1 0\n")), MeshFormat::off);
  EXPECT_EQ(sniff_format(bytes_of("# exported\n\nmtllib a.mtl\no x\nv 1 2 3\n")), MeshFormat::obj);
  EXPECT_EQ(sniff_format(bytes_of("hello world\nv 1 2 3\n")), std::nullopt);
  EXPECT_EQ(sniff_format(bytes_of("plywood\n")), std::nullopt);
  EXPECT_EQ(sniff_format({}), std::nullopt);
}

TEST(MeshReader, ContentWinsOverAMisleadingExtension) {
  ScratchDir dir;
  const TriangleMesh mesh = make_icosphere(1.0, 1);
  write_bytes(dir / "really_obj.ply", to_obj(mesh));
  const ReadResult read = read_mesh(dir / "really_obj.ply");
  EXPECT_EQ(read.stats.format, MeshFormat::obj);
  EXPECT_EQ(read.mesh.vertex_count(), mesh.vertex_count());
}

TEST(MeshReader, OffWithoutKeywordIsReadByExtension) {
  ScratchDir dir;
  write_bytes(dir / "bare.off", "3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  EXPECT_EQ(read_mesh(dir / "bare.off").mesh.triangle_count(), 1u);
}

TEST(MeshReader, ProbeAnswersFromTheHeader) {
  ScratchDir dir;
  const TriangleMesh mesh = make_icosphere(1.0, 2);
  write_bytes(dir / "a.ply", to_ascii_ply(mesh));
  const MeshHeader ply = probe_mesh(dir / "a.ply");
  EXPECT_EQ(ply.format, MeshFormat::ply);
  EXPECT_FALSE(ply.binary);
  EXPECT_EQ(ply.vertex_count, mesh.vertex_count());
  write_bytes(dir / "a.obj", to_obj(mesh));
  const MeshHeader obj = probe_mesh(dir / "a.obj");
  EXPECT_EQ(obj.format, MeshFormat::obj);
  EXPECT_FALSE(obj.vertex_count.has_value());
  write_bytes(dir / "a.stl", to_ascii_stl(mesh));
  EXPECT_EQ(probe_mesh(dir / "a.stl").format, MeshFormat::stl);
  // A header that lies about its counts is refused by the probe already.
  write_bytes(dir / "lie.ply",
              "ply\nformat binary_little_endian 1.0\nelement vertex 2147483648\n"
              "property float x\nproperty float y\nproperty float z\nend_header\n");
  expect_format_error([&] { probe_mesh(dir / "lie.ply"); }, "2147483648");
}

TEST(MeshReader, MissingFileIsAnIoErrorNamingThePath) {
  try {
    read_mesh("/nonexistent/dir/scan.ply");
    FAIL();
  } catch (const IoError& error) {
    EXPECT_NE(std::string(error.what()).find("/nonexistent/dir/scan.ply"), std::string::npos);
    EXPECT_NE(std::string(error.what()).find("No such file"), std::string::npos);
  }
  ScratchDir dir;
  EXPECT_THROW(read_mesh(dir.path()), IoError);
}

TEST(MeshReader, StanfordBunny) {
  const std::filesystem::path bunny =
      std::filesystem::path(COUNTERSHADE_SHARED_MESHES) / "stanford-bunny.obj";
  if (!std::filesystem::exists(bunny)) {
    GTEST_SKIP() << "sample scan " << bunny << " is absent (the shared meshes folder is not "
                 << "beside this clone); skipping";
  }
  const auto start = std::chrono::steady_clock::now();
  const ReadResult read = read_mesh(bunny);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  RecordProperty("read_ms", std::to_string(ms));
  EXPECT_EQ(read.stats.format, MeshFormat::obj);
  EXPECT_EQ(read.mesh.vertex_count(), 35947u);
  EXPECT_EQ(read.mesh.triangle_count(), 69451u);
  EXPECT_FALSE(read.mesh.has_colors());
}

/// About 2.5 MB of binary PLY: enough for several progress reports and cancellation checks.
std::string large_binary_ply() {
  return to_binary_ply(make_icosphere(1.0, 6), std::endian::little);
}

TEST(MeshReader, ReportsReadProgressUpToOne) {
  const std::string data = large_binary_ply();
  std::vector<double> fractions;
  RunControl control;
  control.on_progress = [&](Stage stage, double fraction) {
    EXPECT_EQ(stage, Stage::read);
    fractions.push_back(fraction);
  };
  read_mesh(bytes_of(data), MeshFormat::ply, "big.ply", control);
  ASSERT_GE(fractions.size(), 3u);
  EXPECT_EQ(fractions.front(), 0.0);
  EXPECT_EQ(fractions.back(), 1.0);
  EXPECT_TRUE(std::is_sorted(fractions.begin(), fractions.end()));
}

TEST(MeshReader, CancelsWhileReading) {
  const std::string data = large_binary_ply();
  std::stop_source stop;
  RunControl control;
  control.stop = stop.get_token();
  double last = 0.0;
  control.on_progress = [&](Stage, double fraction) {
    last = fraction;
    if (fraction > 0.2) stop.request_stop();
  };
  EXPECT_THROW(read_mesh(bytes_of(data), MeshFormat::ply, "big.ply", control), Canceled);
  EXPECT_LT(last, 1.0);

  ScratchDir dir;
  write_bytes(dir / "big.ply", data);
  std::stop_source stopped;
  stopped.request_stop();
  RunControl already;
  already.stop = stopped.get_token();
  EXPECT_THROW(read_mesh(dir / "big.ply", already), Canceled);
}

TEST(MeshReader, ConcurrentReadsAreIndependent) {
  const std::string data = to_binary_ply(make_icosphere(1.0, 4), std::endian::big);
  std::vector<std::thread> threads;
  std::atomic<int> good{0};
  for (int i = 0; i < 4; ++i) {
    threads.emplace_back([&] {
      if (read_mesh(bytes_of(data), MeshFormat::ply, "x").mesh.vertex_count() == 2562) ++good;
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(good, 4);
}

}  // namespace
}  // namespace countershade::testing
