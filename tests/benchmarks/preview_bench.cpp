// Textured previews (issue 13) against untextured ones, on the Stanford bunny at 50 mm with a
// generated box atlas (testing::box_atlas) of 1024 and 4096 texels: the median of five renders
// of the plain and the enhanced front view, per vertex (the scan's colours sampled at the
// vertices, as before textured previews) and from the texture, at 512 and 1024 px; then what a
// job keeps for later previews: the seconds to write and read its preview inputs and their
// bytes, with and without the texture file. A plain program that prints a table.
//
//   preview_bench [--mesh PATH] [--rays K] [--threads T]
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <tbb/global_control.h>
#include <unistd.h>

#include "engine/io/mesh_reader.h"
#include "engine/pipeline/enhance.h"
#include "engine/preview/preview.h"
#include "engine/preview/preview_inputs.h"
#include "support/textured_fixtures.h"

namespace cs = countershade;

namespace {

using Clock = std::chrono::steady_clock;

double seconds_of(const std::function<void()>& work) {
  const auto start = Clock::now();
  work();
  return std::chrono::duration<double>(Clock::now() - start).count();
}

double median_ms(const std::function<void()>& work) {
  std::vector<double> times;
  for (int i = 0; i < 5; ++i) times.push_back(1e3 * seconds_of(work));
  std::sort(times.begin(), times.end());
  return times[2];
}

void run(const std::filesystem::path& mesh_path, int texels, int rays) {
  cs::Params p;
  p.height_mm = 50;
  p.orient = cs::Orientation::y_up;
  p.rays = rays;
  p.texture.resolution = cs::TextureResolution::vertex;  // the previews cost the same either way
  const cs::TexturedMesh textured = cs::testing::box_atlas(cs::read_mesh(mesh_path).mesh, texels);
  const cs::Result r = cs::enhance(textured, p);
  cs::Result untextured = r;  // the same result, shown per vertex
  untextured.textured_mm.reset();
  untextured.scan_images.clear();
  const cs::PreviewRenderer renderer(r.mesh_mm);
  for (const int size : {512, 1024})
    for (const cs::PreviewKind kind : {cs::PreviewKind::plain, cs::PreviewKind::enhanced}) {
      cs::PreviewOptions options;
      options.kind = kind;
      options.size_px = size;
      const double vertex_ms =
          median_ms([&] { cs::render_preview(renderer, untextured, options); });
      const double texture_ms = median_ms([&] { cs::render_preview(renderer, r, options); });
      std::printf("%6d %5d  %-8s %10.1f %10.1f %6.2f\n", texels, size,
                  std::string(cs::preview_kind_name(kind)).c_str(), vertex_ms, texture_ms,
                  texture_ms / vertex_ms);
      std::fflush(stdout);
    }
  const auto dir = std::filesystem::temp_directory_path() /
                   ("countershade_preview_bench_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  for (const cs::Result* result : std::array<const cs::Result*, 2>{&untextured, &r}) {
    const auto ply = dir / "preview-inputs.ply", texture = dir / "preview-inputs.texture";
    std::filesystem::remove(texture);
    const double write_s = seconds_of([&] { cs::write_preview_inputs(ply, *result); });
    const double read_s = seconds_of([&] { cs::read_preview_inputs(ply); });
    const auto texture_bytes =
        std::filesystem::exists(texture) ? std::filesystem::file_size(texture) : 0;
    std::printf(
        "%6d inputs %-8s write %6.2f s, read %6.2f s, PLY %5.1f MB, texture file %5.1f MB\n",
        texels, result->textured_mm ? "textured" : "vertex", write_s, read_s,
        static_cast<double>(std::filesystem::file_size(ply)) / 1e6,
        static_cast<double>(texture_bytes) / 1e6);
  }
  std::filesystem::remove_all(dir);
}

}  // namespace

int main(int argc, char** argv) {
  std::filesystem::path mesh =
      std::filesystem::path(COUNTERSHADE_SHARED_MESHES) / "stanford-bunny.obj";
  int rays = 64, threads = 0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string_view key = argv[i];
    if (key == "--mesh")
      mesh = argv[i + 1];
    else if (key == "--rays")
      rays = std::atoi(argv[i + 1]);
    else if (key == "--threads")
      threads = std::atoi(argv[i + 1]);
  }
  if (!std::filesystem::exists(mesh)) {
    std::fprintf(stderr, "preview_bench: %s is absent\n", mesh.c_str());
    return 2;
  }
  std::optional<tbb::global_control> limit;
  if (threads > 0) limit.emplace(tbb::global_control::max_allowed_parallelism, threads);
  std::printf("%s at 50 mm, median of 5 renders (ms), front view, supersampling 2\n",
              mesh.filename().c_str());
  std::printf("texels  size  kind      per-vertex   texture  ratio\n");
  for (const int texels : {1024, 4096}) run(mesh, texels, rays);
  return 0;
}
