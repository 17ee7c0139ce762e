// Texel-resolution shading (issue 13) on the Stanford bunny at 50 mm (or --height-mm): texels
// shaded, shading points, occlusion rays per second at the shading points against the vertex
// path's in the same run, seconds (the texture step, of it the occlusion and the detail
// scores, the whole run and the process's CPU seconds) and peak memory, for a 1024 and a 4096
// texel texture; for a texel run, the detail score (enhanced) of the texture output and of the
// vertex output at the same shading points (TextureSummary::detail_score), and the shading
// points whose occlusion was traced (texel_stage.h: only where it is not linear). A plain program
// that prints a table (one run of a case is the measurement); each case runs in its own
// process so that its peak RSS (getrusage) is its own.
//
// The bunny has no texture: it gets a generated box atlas (testing::box_atlas).
//
//   texel_bench [--mesh PATH] [--rays K] [--height-mm H] [--texels N]
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "engine/io/mesh_reader.h"
#include "engine/pipeline/enhance.h"
#include "support/textured_fixtures.h"

namespace cs = countershade;

namespace {

void run_case(const std::filesystem::path& mesh_path, int texels, cs::TextureResolution resolution,
              int rays, double height_mm) {
  cs::Params p;
  p.height_mm = height_mm;
  p.orient = cs::Orientation::y_up;
  p.rays = rays;
  p.texture.resolution = resolution;
  const cs::TexturedMesh textured = cs::testing::box_atlas(cs::read_mesh(mesh_path).mesh, texels);
  const cs::Result r = cs::enhance(textured, p);
  const cs::TextureSummary& t = *r.report.texture;
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const double vertex_rps = r.report.ambient_occlusion.rays_per_second;
  const bool texel = resolution == cs::TextureResolution::texel;
  const double cpu_s = static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
                       1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
  const double ao_s =
      texel && t.ao_rays_per_second > 0 ? static_cast<double>(t.ao_rays) / t.ao_rays_per_second : 0;
  std::printf(
      "%5d  %-6s %9zu %9zu %7.3f %7.3f %10.2f %10.2f %6.3f %7.2f %7.2f %7.2f %8.2f %7.1f %8.0f",
      texels, texel ? "texel" : "vertex", t.texels_shaded,
      texel ? t.shading_vertices : r.mesh_mm.vertex_count(), texel ? t.texel_mm : 0.0,
      texel ? t.longest_edge_mm : 0.0, vertex_rps / 1e6, t.ao_rays_per_second / 1e6,
      texel && vertex_rps > 0 ? t.ao_rays_per_second / vertex_rps : 0.0, t.seconds, ao_s,
      t.detail_score_seconds, r.report.seconds.total, cpu_s,
      static_cast<double>(usage.ru_maxrss) / 1024.0);
  std::printf(" %8zu", texel ? t.ao_rays / static_cast<std::size_t>(rays) : 0);
  if (t.detail_score && t.vertex_detail_score)
    std::printf("  %6.3f %6.3f %6.3f", t.detail_score->plain, t.vertex_detail_score->enhanced,
                t.detail_score->enhanced);
  std::printf("   (vertex score %.3f -> %.3f)\n", r.report.detail_score.plain,
              r.report.detail_score.enhanced);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  std::filesystem::path mesh =
      std::filesystem::path(COUNTERSHADE_SHARED_MESHES) / "stanford-bunny.obj";
  int rays = 256;
  double height_mm = 50.0;
  std::vector<int> sizes{1024, 4096};
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string_view key = argv[i];
    if (key == "--mesh")
      mesh = argv[i + 1];
    else if (key == "--rays")
      rays = std::atoi(argv[i + 1]);
    else if (key == "--height-mm")
      height_mm = std::atof(argv[i + 1]);
    else if (key == "--texels")
      sizes = {std::atoi(argv[i + 1])};
  }
  if (!std::filesystem::exists(mesh)) {
    std::fprintf(stderr, "texel_bench: %s is absent\n", mesh.c_str());
    return 2;
  }
  std::printf(
      "%s at %g mm, %d rays; Mrays/s of the vertex AO and of the texel AO in the same "
      "process, their ratio; seconds of the texture step, of its AO and its detail scores, of "
      "the run, CPU seconds, peak RSS MB; at the shading points the plain score, the vertex "
      "output's and the texture output's\n",
      mesh.filename().c_str(), height_mm, rays);
  std::printf(
      "texels res    shaded    points texel_mm edge_mm  vertexMr/s texelMr/s  ratio   tex_s    "
      "ao_s score_s  total_s   cpu_s   rss_MB   traced   plain vertex texture\n");
  std::fflush(stdout);
  for (const int texels : sizes)
    for (const auto resolution : {cs::TextureResolution::vertex, cs::TextureResolution::texel}) {
      const pid_t child = fork();
      if (child == 0) {
        run_case(mesh, texels, resolution, rays, height_mm);
        std::_Exit(0);
      }
      int status = 0;
      waitpid(child, &status, 0);
      if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        std::fprintf(stderr, "texel_bench: the %d-texel case failed\n", texels);
        return 1;
      }
    }
  return 0;
}
