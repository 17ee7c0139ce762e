// Every heat blur of one enhance job, stage by stage, with the conjugate-gradient solver and the
// default one in the same run (issue 12: scattering plus detail score under 1 s on 0.8M
// vertices at 1 thread, results within 1e-4 of the conjugate gradients'). For each mesh:
//   - the job's blurs as enhance() runs them: scattering (AO at the scattering radius), the
//     convexity glow (3 coordinates x 2 sigmas), the detail score (3 fields at band_mm), each
//     in seconds, with the polynomial degree used and the largest difference from the
//     conjugate-gradient result;
//   - the whole `countershade enhance` command on the mesh written as binary PLY, 1 run, and
//     the report's stage seconds; with --baseline-cli=PATH also an older build's, for a before
//     and after in one run.
// Meshes: the Stanford bunny from ../shared/meshes (35,947 vertices) and a generated bumpy
// sphere of 49,806 vertices (a stand-in for a 50k scan), each as read and midpoint-subdivided
// twice (575k and 797k vertices); --mesh=PATH adds a file of your own.
//
//   build/tests/benchmarks/blur_bench [--rays=64] [--threads=1] [--subdivisions=2]
//       [--mesh=PATH] [--baseline-cli=PATH] [--skip-cli] [--reorder]
//       [--save-fields=DIR] [--compare-fields=DIR]
// --reorder adds each subdivided mesh again with its vertices in breadth-first order, to show
// what the vertex order costs. --save-fields writes the default solver's blurred AO, glow and
// detail scores of each mesh to DIR; --compare-fields prints the largest difference from the
// ones saved there, for a before and after of a solver change across two builds (the AO is
// seeded, so both runs blur the same field).

#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include <tbb/global_control.h>
#include <nlohmann/json.hpp>

#include "engine/ao/ambient_occlusion.h"
#include "engine/ao/ray_scene.h"
#include "engine/geometry/prepare.h"
#include "engine/geometry/print_size.h"
#include "engine/io/mesh_reader.h"
#include "engine/io/mesh_writer.h"
#include "engine/numerical/cotan_laplacian.h"
#include "engine/numerical/heat_polynomial.h"
#include "engine/numerical/scattering.h"
#include "engine/shading/convexity_glow.h"
#include "engine/shading/counter_shading.h"
#include "engine/shading/detail_score.h"
#include "support/test_meshes.h"

namespace countershade {
namespace {

using Clock = std::chrono::steady_clock;

struct Config {
  int rays = 64;
  int threads = 1;
  int subdivisions = 2;
  std::string mesh;
  std::string cli = COUNTERSHADE_CLI;
  std::string baseline_cli;
  bool skip_cli = false;
  bool reorder = false;
  std::string save_fields, compare_fields;
};

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

/// CPU seconds of this process: at one thread the work itself, whatever else the machine runs.
double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

/// Each triangle split into four at its edge midpoints; shared edges share their midpoint.
TriangleMesh midpoint_subdivision(const TriangleMesh& in) {
  TriangleMesh out;
  out.positions = in.positions;
  std::unordered_map<std::uint64_t, std::uint32_t> midpoint;
  midpoint.reserve(in.triangles.size() * 2);
  auto middle = [&](std::uint32_t a, std::uint32_t b) {
    const std::uint64_t key = (std::uint64_t{std::min(a, b)} << 32) | std::max(a, b);
    const auto [it, added] = midpoint.try_emplace(key, 0u);
    if (added) {
      it->second = static_cast<std::uint32_t>(out.positions.size());
      const Vec3f& p = in.positions[a];
      const Vec3f& q = in.positions[b];
      out.positions.push_back(Vec3f{(p.x + q.x) / 2.0f, (p.y + q.y) / 2.0f, (p.z + q.z) / 2.0f});
    }
    return it->second;
  };
  out.triangles.reserve(in.triangles.size() * 4);
  for (const auto& t : in.triangles) {
    const std::uint32_t ab = middle(t[0], t[1]), bc = middle(t[1], t[2]), ca = middle(t[2], t[0]);
    out.triangles.push_back({t[0], ab, ca});
    out.triangles.push_back({ab, t[1], bc});
    out.triangles.push_back({ca, bc, t[2]});
    out.triangles.push_back({ab, bc, ca});
  }
  return out;
}

/// The mesh with its vertices renumbered in breadth-first order from vertex 0 (Cuthill-McKee
/// without the degree sort): neighbours get near indices, so a pass over the mesh reads
/// memory nearly in order. For measuring how much the vertex order costs the solvers.
TriangleMesh breadth_first_order(const TriangleMesh& in) {
  const std::size_t n = in.vertex_count();
  std::vector<std::vector<std::uint32_t>> around(n);
  for (const auto& t : in.triangles)
    for (int c = 0; c < 3; ++c) around[t[c]].push_back(t[(c + 1) % 3]);
  std::vector<std::uint32_t> new_index(n, UINT32_MAX), queue;
  queue.reserve(n);
  for (std::uint32_t seed = 0; seed < n; ++seed) {
    if (new_index[seed] != UINT32_MAX) continue;
    new_index[seed] = static_cast<std::uint32_t>(queue.size());
    queue.push_back(seed);
    for (std::size_t head = queue.size() - 1; head < queue.size(); ++head)
      for (const std::uint32_t w : around[queue[head]])
        if (new_index[w] == UINT32_MAX) {
          new_index[w] = static_cast<std::uint32_t>(queue.size());
          queue.push_back(w);
        }
  }
  TriangleMesh out;
  out.positions.resize(n);
  for (std::size_t v = 0; v < n; ++v) out.positions[new_index[v]] = in.positions[v];
  for (const auto& t : in.triangles)
    out.triangles.push_back({new_index[t[0]], new_index[t[1]], new_index[t[2]]});
  return out;
}

double max_difference(std::span<const float> a, std::span<const float> b) {
  double worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, double(std::abs(a[i] - b[i])));
  return worst;
}

/// The job's blurs, as run_pipeline in engine/pipeline/enhance.cpp runs them.
struct JobBlurs {
  double build_s = 0, scattering_s = 0, glow_s = 0, detail_score_s = 0;
  std::vector<float> blurred, glow;
  DetailScore score;
  int degree_scattering = 0, degree_glow = 0, degree_score = 0;
};

JobBlurs run_job_blurs(const PreparedMesh& m, const std::vector<float>& ao, HeatSolver solver,
                       const RunControl& control) {
  JobBlurs job;
  const double radius = ScatteringOptions{}.radius_mm;
  double start = cpu_seconds();
  const HeatDiffusion heat(m.mesh, m.adjacency, solver);
  job.build_s = cpu_seconds() - start;
  start = cpu_seconds();
  job.blurred = heat.blur(ao, radius, control);
  job.scattering_s = cpu_seconds() - start;
  start = cpu_seconds();
  job.glow = convexity_glow(m.mesh, m.normals, heat, radius, {}, control);
  job.glow_s = cpu_seconds() - start;
  const std::vector<float> shading = print_shading(job.blurred, job.glow);
  const CounterShade shade = counter_shade(ao, shading, ShadingOptions{});
  DetailScoreInputs inputs;
  inputs.ao = ao;
  inputs.shading = shading;
  inputs.colors = shade.colors;
  start = cpu_seconds();
  job.score = detail_score(m.mesh, inputs, control, &heat);
  job.detail_score_s = cpu_seconds() - start;

  const GlowModel glow;
  const double walk = radius / glow.gaussian_per_walk_radius;
  const BlurTerm scattering[] = {{radius, 1.0}};
  const BlurTerm glow_terms[] = {{glow.fine_sigma * walk, glow.fine_weight},
                                 {glow.coarse_sigma * walk, 1 - glow.fine_weight}};
  const BlurTerm band[] = {{inputs.band_mm, 1.0}};
  job.degree_scattering = heat.polynomial_degree(scattering);
  job.degree_glow = heat.polynomial_degree(glow_terms);
  job.degree_score = heat.polynomial_degree(band);
  return job;
}

struct CliRun {
  int exit = -1;
  double wall_s = 0, cpu_s = 0, peak_mib = 0;
  nlohmann::json seconds;
};

CliRun run_cli(const std::string& cli, const std::filesystem::path& in,
               const std::filesystem::path& dir, const Config& config) {
  const std::string out = (dir / "out.wrl").string(), report = (dir / "report.json").string();
  const std::string rays = std::to_string(config.rays), threads = std::to_string(config.threads);
  std::filesystem::remove(report);
  CliRun run;
  const auto start = Clock::now();
  const pid_t child = fork();
  if (child == 0) {
    execl(cli.c_str(), cli.c_str(), "enhance", in.c_str(), "-o", out.c_str(), "--rays",
          rays.c_str(), "--threads", threads.c_str(), "--report", report.c_str(), "--quiet",
          static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  rusage usage{};
  wait4(child, &status, 0, &usage);
  run.wall_s = seconds_since(start);
  run.cpu_s = static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
              1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
  run.peak_mib = static_cast<double>(usage.ru_maxrss) / 1024.0;
  run.exit = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (std::ifstream file(report); file) run.seconds = nlohmann::json::parse(file)["seconds"];
  return run;
}

void print_cli(const char* label, const CliRun& run) {
  auto s = [&](const char* key) {
    return run.seconds.contains(key) ? run.seconds[key].get<double>() : -1.0;
  };
  std::printf(
      "  CLI %-9s exit %d  cpu %6.2f s  wall %6.2f s  peak %6.0f MiB | report (wall): scattering "
      "%6.3f  shading %6.3f  detail_score %6.3f  ambient_occlusion %6.3f  total %6.2f\n",
      label, run.exit, run.cpu_s, run.wall_s, run.peak_mib, s("scattering"), s("shading"),
      s("detail_score"), s("ambient_occlusion"), s("total"));
}

/// Why the polynomial does or does not serve: the spectrum bound, which sets the degree, and the
/// spread of the per-vertex stiffness 2 L_ii / M_i (1/mm^2), whose largest value is the row
/// Gershgorin bound.
void print_stiffness(const PreparedMesh& m) {
  const CotanLaplacian l = build_cotan_laplacian(m.mesh, m.adjacency);
  std::vector<double> stiffness;
  for (std::size_t i = 0; i < l.size(); ++i)
    if (l.areas[i] > 0) stiffness.push_back(2 * l.diagonal[i] / l.areas[i]);
  std::sort(stiffness.begin(), stiffness.end());
  if (stiffness.empty()) return;
  std::vector<double> mass = l.areas;  // as HeatDiffusion takes them
  for (double& a : mass)
    if (!(a > 0)) a = 1;
  const double start = cpu_seconds(), bound = heat_spectrum_bound(l, mass);
  std::printf("  spectrum bound (heat_spectrum_bound): %.4g, in %.3f s\n", bound,
              cpu_seconds() - start);
  auto at = [&](double q) {
    return stiffness[std::min(stiffness.size() - 1,
                              static_cast<std::size_t>(q * static_cast<double>(stiffness.size())))];
  };
  std::printf(
      "  stiffness 2 L_ii / M_i: median %.3g, 99%% %.3g, 99.9%% %.3g, 99.99%% %.3g, max %.3g; "
      "above 4x median: %zu vertices\n",
      at(0.5), at(0.99), at(0.999), at(0.9999), stiffness.back(),
      static_cast<std::size_t>(stiffness.end() -
                               std::upper_bound(stiffness.begin(), stiffness.end(), 4 * at(0.5))));
}

/// The default solver's outputs of one mesh saved by --save-fields: the blurred AO and the
/// glow as raw floats, then the two detail scores as doubles.
std::filesystem::path fields_file(const std::string& dir, const std::string& mesh_name) {
  std::string name = mesh_name;
  for (char& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return std::filesystem::path(dir) / (name + ".fields");
}

void save_fields(const std::filesystem::path& file, const JobBlurs& job) {
  std::filesystem::create_directories(file.parent_path());
  std::ofstream out(file, std::ios::binary);
  const double scores[] = {job.score.plain, job.score.enhanced};
  out.write(reinterpret_cast<const char*>(job.blurred.data()),
            static_cast<std::streamsize>(job.blurred.size() * sizeof(float)));
  out.write(reinterpret_cast<const char*>(job.glow.data()),
            static_cast<std::streamsize>(job.glow.size() * sizeof(float)));
  out.write(reinterpret_cast<const char*>(scores), sizeof scores);
  if (!out) std::printf("  could not write %s\n", file.c_str());
}

void compare_fields(const std::filesystem::path& file, const JobBlurs& job) {
  std::ifstream in(file, std::ios::binary);
  std::vector<float> blurred(job.blurred.size()), glow(job.glow.size());
  double scores[2] = {};
  in.read(reinterpret_cast<char*>(blurred.data()),
          static_cast<std::streamsize>(blurred.size() * sizeof(float)));
  in.read(reinterpret_cast<char*>(glow.data()),
          static_cast<std::streamsize>(glow.size() * sizeof(float)));
  in.read(reinterpret_cast<char*>(scores), sizeof scores);
  if (!in || in.peek() != std::char_traits<char>::eof()) {
    std::printf("  %s is missing or of another mesh: not compared\n", file.c_str());
    return;
  }
  std::printf(
      "  largest |automatic - saved|: blurred %.2e, glow %.2e, score plain %.2e, enhanced %.2e\n",
      max_difference(job.blurred, blurred), max_difference(job.glow, glow),
      std::abs(job.score.plain - scores[0]), std::abs(job.score.enhanced - scores[1]));
}

void bench_mesh(const std::string& name, const TriangleMesh& mesh, const Config& config) {
  PreparedMesh m = prepare_mesh(TriangleMesh(mesh));
  const Placement placement = place_for_print(m.mesh.positions, SizeRequest{});  // 100 mm tall
  for (auto& p : m.mesh.positions) p = placement.apply(p);
  for (auto& n : m.normals) n = placement.apply_to_normal(n);
  std::printf("\n%s: %zu vertices, %zu triangles, 100 mm tall, %d rays, %d thread(s)\n",
              name.c_str(), m.mesh.vertex_count(), m.mesh.triangle_count(), config.rays,
              config.threads);
  print_stiffness(m);
  RunControl control;
  control.threads = config.threads;
  AoOptions ao_options;
  ao_options.rays = config.rays;
  const RayScene scene(shared_ray_device(), m.mesh.positions, m.mesh.triangles);
  const std::vector<float> ao =
      ambient_occlusion(scene, m.mesh.positions, m.normals, ao_options, control);

  const JobBlurs cg = run_job_blurs(m, ao, HeatSolver::conjugate_gradient, control);
  const JobBlurs fast = run_job_blurs(m, ao, HeatSolver::automatic, control);
  std::printf("  CPU seconds\n  %-20s %9s %9s %9s %13s %9s\n", "solver", "build s", "scatter s",
              "glow s", "detail_score s", "scat+det");
  for (const auto& [label, job] :
       {std::pair{"conjugate gradients", &cg}, std::pair{"automatic (default)", &fast}})
    std::printf("  %-20s %9.3f %9.3f %9.3f %13.3f %9.3f\n", label, job->build_s, job->scattering_s,
                job->glow_s, job->detail_score_s, job->scattering_s + job->detail_score_s);
  std::printf("  polynomial degrees (0 = conjugate gradients): scattering %d, glow %d, score %d\n",
              fast.degree_scattering, fast.degree_glow, fast.degree_score);
  std::printf(
      "  largest |automatic - CG|: blurred %.2e, glow %.2e, score plain %.2e, enhanced %.2e\n",
      max_difference(fast.blurred, cg.blurred), max_difference(fast.glow, cg.glow),
      std::abs(fast.score.plain - cg.score.plain),
      std::abs(fast.score.enhanced - cg.score.enhanced));
  if (!config.save_fields.empty()) save_fields(fields_file(config.save_fields, name), fast);
  if (!config.compare_fields.empty())
    compare_fields(fields_file(config.compare_fields, name), fast);

  if (config.skip_cli) return;
  const auto dir = std::filesystem::temp_directory_path() /
                   ("countershade-blur-bench-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  write_ply(dir / "in.ply", mesh, {});
  if (!config.baseline_cli.empty())
    print_cli("baseline", run_cli(config.baseline_cli, dir / "in.ply", dir, config));
  print_cli("this", run_cli(config.cli, dir / "in.ply", dir, config));
  std::filesystem::remove_all(dir);
}

void run(const Config& config) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(config.threads));
  std::vector<std::pair<std::string, TriangleMesh>> meshes;
  const auto bunny = std::filesystem::path(COUNTERSHADE_SHARED_MESHES) / "stanford-bunny.obj";
  if (std::filesystem::exists(bunny))
    meshes.emplace_back("bunny", read_mesh(bunny).mesh);
  else
    std::printf("bunny skipped: %s not found (../shared/meshes is absent)\n", bunny.c_str());
  // 6 x 91^2 vertices before welding the cube's edges: about 50k, like the bust.
  meshes.emplace_back("bumpy sphere 50k", testing::make_bumpy_cube_sphere(50.0, 91, 3.0, 40.0));
  if (!config.mesh.empty()) {
    if (std::filesystem::exists(config.mesh))
      meshes.emplace_back(std::filesystem::path(config.mesh).filename().string(),
                          read_mesh(config.mesh).mesh);
    else
      std::printf("--mesh %s not found: skipped\n", config.mesh.c_str());
  }
  for (const auto& [name, mesh] : meshes) {
    bench_mesh(name, mesh, config);
    TriangleMesh fine = mesh;
    for (int s = 0; s < config.subdivisions; ++s) fine = midpoint_subdivision(fine);
    if (config.subdivisions > 0)
      bench_mesh(name + " subdivided x" + std::to_string(config.subdivisions), fine, config);
    if (config.subdivisions > 0 && config.reorder)
      bench_mesh(name + " subdivided x" + std::to_string(config.subdivisions) +
                     ", breadth-first vertex order",
                 breadth_first_order(fine), config);
  }
}

}  // namespace
}  // namespace countershade

int main(int argc, char** argv) {
  countershade::Config config;
  // Flags are --name=value, except --skip-cli.
  for (const std::string_view arg : std::vector<std::string_view>(argv + 1, argv + argc)) {
    const std::size_t eq = arg.find('=');
    const std::string_view flag = arg.substr(0, eq);
    const std::string value(eq == std::string_view::npos ? "" : arg.substr(eq + 1));
    if (flag == "--rays") {
      config.rays = std::stoi(value);
    } else if (flag == "--threads") {
      config.threads = std::stoi(value);
    } else if (flag == "--subdivisions") {
      config.subdivisions = std::stoi(value);
    } else if (flag == "--mesh") {
      config.mesh = value;
    } else if (flag == "--baseline-cli") {
      config.baseline_cli = value;
    } else if (arg == "--reorder") {
      config.reorder = true;
    } else if (flag == "--save-fields") {
      config.save_fields = value;
    } else if (flag == "--compare-fields") {
      config.compare_fields = value;
    } else if (arg == "--skip-cli") {
      config.skip_cli = true;
    } else {
      std::fprintf(stderr,
                   "usage: %s [--rays=K] [--threads=T] [--subdivisions=S] [--mesh=PATH] "
                   "[--baseline-cli=PATH] [--skip-cli] [--reorder] [--save-fields=DIR] "
                   "[--compare-fields=DIR]\n",
                   argv[0]);
      return 2;
    }
  }
  countershade::run(config);
  return 0;
}
