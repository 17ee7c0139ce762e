// The whole pipeline against the limit of this CPU. Prints, for a generated ~1M-vertex bumpy
// torus: seconds and peak memory of each engine stage; then, for the whole `countershade
// enhance` command on a ~0.8M-vertex binary PLY at 256 rays: wall time, its ratio to the raw
// Embree time for the same rays, and peak memory per input vertex.
//
//   build/tests/benchmarks/pipeline_bench [--vertices=N] [--cli-vertices=N] [--rays=K]
//   [--threads=T]
//
// Raw time: the engine's own rays (ambient_occlusion_rays) for a sample of vertices, stored
// ahead and traced with rtcOccluded1M in parallel with no other work; the rate scaled to all
// rays of the mesh. Peak memory per stage: VmHWM after resetting it (/proc/self/clear_refs).

#include <embree3/rtcore.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "engine/ao/ambient_occlusion.h"
#include "engine/ao/detail/embree_ray.h"
#include "engine/ao/ray_scene.h"
#include "engine/geometry/prepare.h"
#include "engine/geometry/print_size.h"
#include "engine/io/mesh_reader.h"
#include "engine/io/mesh_writer.h"
#include "engine/numerical/scattering.h"
#include "engine/shading/counter_shading.h"

namespace countershade {
namespace {

using Clock = std::chrono::steady_clock;

struct Config {
  std::size_t vertices = 1'000'000;
  std::size_t cli_vertices = 800'000;
  int rays = 256;
  int threads = 2;
  std::string cli = COUNTERSHADE_CLI;
};

/// A torus with fine bumps: real occlusion on its inner side and in the bumps, n x m vertices.
TriangleMesh bumpy_torus(std::size_t target_vertices) {
  const auto m = static_cast<std::size_t>(std::sqrt(static_cast<double>(target_vertices) / 2.5));
  const std::size_t n = target_vertices / m;
  const double big = 40.0, small = 15.0, pi = std::numbers::pi;
  TriangleMesh t;
  t.positions.reserve(n * m);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < m; ++j) {
      const double u = 2 * pi * static_cast<double>(i) / static_cast<double>(n);
      const double v = 2 * pi * static_cast<double>(j) / static_cast<double>(m);
      const double r =
          small + 0.6 * std::sin(37 * u) * std::sin(23 * v) + 0.2 * std::sin(151 * u + 97 * v);
      t.positions.push_back(Vec3f{static_cast<float>((big + r * std::cos(v)) * std::cos(u)),
                                  static_cast<float>((big + r * std::cos(v)) * std::sin(u)),
                                  static_cast<float>(r * std::sin(v))});
    }
  }
  auto at = [&](std::size_t i, std::size_t j) {
    return static_cast<std::uint32_t>((i % n) * m + (j % m));
  };
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < m; ++j) {
      t.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      t.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  return t;
}

void reset_peak_memory() {
  std::ofstream("/proc/self/clear_refs") << "5";
}

double peak_memory_mib() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return 0;
}

template <typename F>
auto stage(const char* name, F&& work) {
  reset_peak_memory();
  const auto start = Clock::now();
  auto value = work();
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  std::printf("  %-22s %9.3f s   peak %8.1f MiB\n", name, seconds, peak_memory_mib());
  return value;
}

/// Raw Embree rate for the engine's rays: a sample of vertices, rays stored ahead.
double raw_rays_per_second(const RayScene& scene, const std::vector<Vec3f>& positions,
                           const std::vector<Vec3f>& normals, const AoOptions& options) {
  const std::size_t samples = std::min<std::size_t>(8192, positions.size());
  const std::size_t stride = positions.size() / samples;
  std::vector<std::vector<RTCRay>> bundles(samples);
  std::size_t total = 0;
  for (std::size_t s = 0; s < samples; ++s) {
    const std::size_t v = s * stride;
    for (const AoRay& r : ambient_occlusion_rays(scene, positions[v], normals[v], v, options))
      bundles[s].push_back(make_occlusion_ray(r.origin, r.direction, r.tnear,
                                              std::numeric_limits<float>::infinity()));
    total += bundles[s].size();
  }
  double best = 0;
  for (int pass = 0; pass < 3; ++pass) {
    const auto start = Clock::now();
    tbb::parallel_for(std::size_t{0}, samples, [&](std::size_t s) {
      RTCIntersectContext context;
      rtcInitIntersectContext(&context);
      auto& rays = bundles[s];
      for (auto& r : rays) r.tfar = std::numeric_limits<float>::infinity();
      rtcOccluded1M(scene.handle(), &context, rays.data(), static_cast<unsigned>(rays.size()),
                    sizeof(RTCRay));
    });
    best = std::max(best, static_cast<double>(total) /
                              std::chrono::duration<double>(Clock::now() - start).count());
  }
  return best;
}

/// RMS of the printed grey (red channel; the base is grey) at 64 and 256 rays against a
/// 4096-ray reference, stratified against plain random directions, on the bunny.
void grey_quality(const Config& config) {
  const auto bunny = std::filesystem::path(COUNTERSHADE_SHARED_MESHES) / "stanford-bunny.obj";
  if (!std::filesystem::exists(bunny)) {
    std::printf("\nquality study skipped: %s not found (../shared/meshes is absent)\n",
                bunny.c_str());
    return;
  }
  PreparedMesh m = prepare_mesh(read_mesh(bunny).mesh);
  const Placement p = place_for_print(m.mesh.positions, SizeRequest{});
  for (auto& v : m.mesh.positions) v = p.apply(v);
  for (auto& n : m.normals) n = p.apply_to_normal(n);
  const RayScene scene(shared_ray_device(), m.mesh.positions, m.mesh.triangles);
  const HeatDiffusion heat(m.mesh, m.adjacency);
  auto grey = [&](int rays, SampleSequence sequence, std::uint64_t seed) {
    AoOptions o;
    o.rays = rays;
    o.sequence = sequence;
    o.seed = seed;
    const auto ao = ambient_occlusion(scene, m.mesh.positions, m.normals, o);
    const auto blurred = heat.blur(ao, ScatteringOptions{}.radius_mm);
    std::vector<float> g;
    for (const auto& c : counter_shade(ao, blurred, ShadingOptions{}).colors) g.push_back(c.r);
    return g;
  };
  auto rms = [](const std::vector<float>& a, const std::vector<float>& b) {
    double sum = 0;
    for (std::size_t i = 0; i < a.size(); ++i) sum += double(a[i] - b[i]) * (a[i] - b[i]);
    return std::sqrt(sum / static_cast<double>(a.size()));
  };
  (void)config;
  const auto reference = grey(4096, SampleSequence::stratified, 12345);
  std::printf("\nfinal grey on the bunny (%zu vertices), RMS against a 4096-ray reference:\n",
              m.mesh.vertex_count());
  std::printf("  rays   stratified   random\n");
  for (int rays : {64, 256}) {
    std::printf("  %4d   %10.4f   %6.4f\n", rays,
                rms(grey(rays, SampleSequence::stratified, 1), reference),
                rms(grey(rays, SampleSequence::random, 1), reference));
  }
}

void run(const Config& config) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(config.threads));
  const auto dir =
      std::filesystem::temp_directory_path() / ("countershade-bench-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  AoOptions ao_options;
  ao_options.rays = config.rays;

  std::printf("pipeline stages, %d rays, %d threads\n", config.rays, config.threads);
  {
    const TriangleMesh generated = bumpy_torus(config.vertices);
    write_ply(dir / "torus.ply", generated, {});
  }
  ReadResult read = stage("read (binary PLY)", [&] { return read_mesh(dir / "torus.ply"); });
  const std::size_t vertices = read.mesh.vertex_count();
  std::printf("  mesh: %zu vertices, %zu triangles\n", vertices, read.mesh.triangle_count());
  const auto whole_start = Clock::now();
  PreparedMesh prepared = stage("prepare", [&] { return prepare_mesh(std::move(read.mesh)); });
  const Placement placement = stage("size", [&] {
    const SizeRequest request;  // 100 mm tall, shrunk to fit: the CLI's default
    const Placement p = place_for_print(prepared.mesh.positions, request);
    for (auto& v : prepared.mesh.positions) v = p.apply(v);
    for (auto& n : prepared.normals) n = p.apply_to_normal(n);
    return p;
  });
  (void)placement;
  const RayScene scene = stage("ray scene (Embree)", [&] {
    return RayScene(shared_ray_device(), prepared.mesh.positions, prepared.mesh.triangles);
  });
  const auto ao_start = Clock::now();
  const std::vector<float> ao = stage("ambient occlusion", [&] {
    return ambient_occlusion(scene, prepared.mesh.positions, prepared.normals, ao_options);
  });
  const double ao_seconds = std::chrono::duration<double>(Clock::now() - ao_start).count();
  const std::vector<float> blurred = stage("scattering (heat)", [&] {
    return simulate_scattering(prepared.mesh, prepared.adjacency, ao, ScatteringOptions{});
  });
  const CounterShade shade =
      stage("counter-shading", [&] { return counter_shade(ao, blurred, ShadingOptions{}); });
  stage("write VRML", [&] {
    write_vrml(dir / "torus.wrl", prepared.mesh, shade.colors);
    return 0;
  });
  const double whole = std::chrono::duration<double>(Clock::now() - whole_start).count();
  const double rays = static_cast<double>(vertices) * config.rays;
  const double raw =
      raw_rays_per_second(scene, prepared.mesh.positions, prepared.normals, ao_options);
  std::printf("  whole (prepare..write)  %8.3f s\n", whole);
  // The other print formats, outside the whole (a job writes all four, the CLI one).
  const auto write_as = [&](const char* name, const char* file, auto write) {
    stage(name, [&] {
      write(dir / file);
      return 0;
    });
    std::printf("    %-20s %9.1f MiB on disk\n", file,
                static_cast<double>(std::filesystem::file_size(dir / file)) / (1024.0 * 1024.0));
  };
  write_as("write PLY", "torus.ply",
           [&](const auto& path) { write_ply(path, prepared.mesh, shade.colors); });
  write_as("write 3MF", "torus.3mf",
           [&](const auto& path) { write_3mf(path, prepared.mesh, shade.colors); });
  write_as("write OBJ", "torus.obj",
           [&](const auto& path) { write_obj(path, prepared.mesh, shade.colors); });
  std::printf(
      "    %-20s %9.1f MiB on disk\n", "torus.wrl",
      static_cast<double>(std::filesystem::file_size(dir / "torus.wrl")) / (1024.0 * 1024.0));
  std::printf("  AO stage: %.1f M rays/s; raw Embree, same rays: %.1f M rays/s; ratio %.0f %%\n",
              rays / ao_seconds / 1e6, raw / 1e6, 100.0 * (rays / ao_seconds) / raw);

  // The whole command on a 0.8M-vertex file, in a child process so its peak memory is its own.
  {
    const TriangleMesh generated = bumpy_torus(config.cli_vertices);
    write_ply(dir / "scan.ply", generated, {});
  }
  const ReadResult scan = read_mesh(dir / "scan.ply");
  PreparedMesh scan_prepared = prepare_mesh(TriangleMesh(scan.mesh));
  SizeRequest request;
  const Placement p = place_for_print(scan_prepared.mesh.positions, request);
  for (auto& v : scan_prepared.mesh.positions) v = p.apply(v);
  for (auto& n : scan_prepared.normals) n = p.apply_to_normal(n);
  const RayScene scan_scene(shared_ray_device(), scan_prepared.mesh.positions,
                            scan_prepared.mesh.triangles);
  const double scan_raw = raw_rays_per_second(scan_scene, scan_prepared.mesh.positions,
                                              scan_prepared.normals, ao_options);
  const double raw_seconds =
      static_cast<double>(scan_prepared.mesh.vertex_count()) * config.rays / scan_raw;

  const std::string out = (dir / "scan.wrl").string(), in = (dir / "scan.ply").string();
  const std::string rays_arg = std::to_string(config.rays),
                    threads_arg = std::to_string(config.threads);
  const auto start = Clock::now();
  const pid_t child = fork();
  if (child == 0) {
    execl(config.cli.c_str(), config.cli.c_str(), "enhance", in.c_str(), "-o", out.c_str(),
          "--rays", rays_arg.c_str(), "--threads", threads_arg.c_str(), "--quiet",
          static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  rusage usage{};
  wait4(child, &status, 0, &usage);
  const double cli_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  std::printf(
      "\nwhole CLI run (read, prepare, build, AO, scattering, write) on %zu vertices, %d rays:\n",
      scan.mesh.vertex_count(), config.rays);
  std::printf("  exit %d, %.2f s; raw ray time %.2f s; ratio %.2f (target <= 1.25)\n",
              WIFEXITED(status) ? WEXITSTATUS(status) : -1, cli_seconds, raw_seconds,
              cli_seconds / raw_seconds);
  std::printf("  peak memory %.1f MiB = %.0f bytes per input vertex (target < 1024)\n",
              static_cast<double>(usage.ru_maxrss) / 1024.0,
              static_cast<double>(usage.ru_maxrss) * 1024.0 /
                  static_cast<double>(scan.mesh.vertex_count()));
  std::filesystem::remove_all(dir);
  grey_quality(config);
}

}  // namespace
}  // namespace countershade

int main(int argc, char** argv) {
  countershade::Config config;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* name) -> const char* {
      const std::string prefix = std::string(name) + "=";
      return a.rfind(prefix, 0) == 0 ? argv[i] + prefix.size() : nullptr;
    };
    if (auto v = value("--vertices"))
      config.vertices = std::strtoull(v, nullptr, 10);
    else if (auto v2 = value("--cli-vertices"))
      config.cli_vertices = std::strtoull(v2, nullptr, 10);
    else if (auto v3 = value("--rays"))
      config.rays = std::atoi(v3);
    else if (auto v4 = value("--threads"))
      config.threads = std::atoi(v4);
    else {
      std::fprintf(stderr, "usage: %s [--vertices=N] [--cli-vertices=N] [--rays=K] [--threads=T]\n",
                   argv[0]);
      return 2;
    }
  }
  countershade::run(config);
  return 0;
}
