// Fewer rays for the same print (issue 12): the final colour of shortened rays and of adaptive
// sampling against a 4096-ray unbounded reference, beside plain stratified rays, on several
// meshes. Prints, per mesh and case: rays cast (exact, whatever the machine's load), the
// ambient occlusion stage's seconds and their ratio to plain 256 rays in the same run, and the
// RMS of the final colour against the reference in 8-bit levels (all three channels), with its
// ratio to plain 256's, both at the vertices and as printed (the difference seen through the
// print's scattering, the engine's heat blur at the default 0.5 mm).
//
//   build/tests/benchmarks/rays_bench [--threads=2] [--reference-rays=4096] [--mesh=NAME]
//
// Meshes: the sample bunny at 50 mm (skipped, saying so, when ../shared/meshes is absent), a
// bumpy torus 20 mm high (its hole: occluders across the ring, far from the surface) and a
// bumpy sphere 50 mm across (only its bumps occlude). Every case runs the whole pipeline with
// the default parameters (mixed light, optimised amplitude, heat scattering), so what is
// compared is what a job prints.

#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/numerical/scattering.h"
#include "engine/pipeline/enhance.h"
#include "support/geometry_meshes.h"
#include "support/test_meshes.h"

namespace cs = countershade;

namespace {

struct Options {
  int threads = 2;
  int reference_rays = 4096;
  std::string only;  // one mesh by name, or all
};

struct Case {
  std::string name;
  int rays = 256;
  std::optional<double> max_ray_mm;
  std::optional<cs::AdaptiveSampling> adaptive;
};

struct Outcome {
  std::vector<cs::Color3f> colors;
  cs::TriangleMesh mesh_mm;  // the same for every case of a mesh
  double ao_seconds = 0;
  std::size_t rays_cast = 0;
};

Outcome run(const cs::TriangleMesh& mesh, double height_mm, const Case& c, std::uint64_t seed) {
  cs::Params p;
  p.height_mm = height_mm;
  p.rays = c.rays;
  p.max_ray_mm = c.max_ray_mm;
  p.adaptive = c.adaptive;
  p.seed = seed;
  cs::Result r = cs::enhance(mesh, p);
  return {std::move(r.colors), std::move(r.mesh_mm), r.report.seconds.ambient_occlusion,
          r.ao_rays_cast};
}

// The same error as the print shows it: the colour difference seen through the print's own
// scattering (the engine's heat blur at the default radius), which hides noise finer than it.
double printed_rms_levels(const cs::HeatDiffusion& print, const std::vector<cs::Color3f>& a,
                          const std::vector<cs::Color3f>& b) {
  const double radius_mm = cs::ScatteringOptions{}.radius_mm;
  double sum = 0;
  for (int channel = 0; channel < 3; ++channel) {
    std::vector<float> d(a.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      const auto pick = [&](const cs::Color3f& c) {
        return channel == 0 ? c.r : channel == 1 ? c.g : c.b;
      };
      d[i] = pick(a[i]) - pick(b[i]);
    }
    for (const float x : print.blur(d, radius_mm)) sum += double(x) * x;
  }
  return 255.0 * std::sqrt(sum / (3.0 * double(a.size())));
}

double rms_levels(const std::vector<cs::Color3f>& a, const std::vector<cs::Color3f>& b) {
  double sum = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (const auto d : {a[i].r - b[i].r, a[i].g - b[i].g, a[i].b - b[i].b}) sum += double(d) * d;
  }
  return 255.0 * std::sqrt(sum / (3.0 * double(a.size())));
}

std::vector<Case> cases() {
  std::vector<Case> list;
  for (int rays : {64, 128, 256, 512, 1024})
    list.push_back({"plain " + std::to_string(rays), rays, std::nullopt, std::nullopt});
  for (double mm : {1.0, 2.0, 5.0, 10.0, 20.0}) {
    char name[64];
    std::snprintf(name, sizeof name, "256, max_ray_mm %g", mm);
    list.push_back({name, 256, mm, std::nullopt});
  }
  for (int first : {32, 64}) {
    for (double error : {0.04, 0.02, 0.01}) {
      for (int cap : {512, 1024}) {
        char name[64];
        std::snprintf(name, sizeof name, "adaptive %d..%d, error %g", first, cap, error);
        list.push_back({name, cap, std::nullopt, cs::AdaptiveSampling{first, error}});
      }
    }
  }
  for (double mm : {5.0, 10.0}) {
    char name[64];
    std::snprintf(name, sizeof name, "adaptive 32..1024, error 0.02, max_ray_mm %g", mm);
    list.push_back({name, 1024, mm, cs::AdaptiveSampling{32, 0.02}});
  }
  return list;
}

// Per-vertex squared colour error (8-bit levels, summed over the channels).
std::vector<double> vertex_errors(const std::vector<cs::Color3f>& a,
                                  const std::vector<cs::Color3f>& b) {
  std::vector<double> e(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    double sum = 0;
    for (const auto d : {a[i].r - b[i].r, a[i].g - b[i].g, a[i].b - b[i].b})
      sum += 255.0 * 255.0 * double(d) * d;
    e[i] = sum;
  }
  return e;
}

// Where plain 256 rays' error lies: the share of the squared error held by the worst 5, 10 and
// 25 % of the vertices, and whether a vertex that is hard for one seed is hard for another
// (correlation of the two seeds' squared errors): what any adaptive sampling could exploit.
void error_concentration(const cs::TriangleMesh& mesh, double height_mm, const Outcome& reference) {
  const Case plain{"plain 256", 256, std::nullopt, std::nullopt};
  const auto e1 = vertex_errors(run(mesh, height_mm, plain, 1).colors, reference.colors);
  const auto e2 = vertex_errors(run(mesh, height_mm, plain, 2).colors, reference.colors);
  std::vector<double> sorted = e1;
  std::sort(sorted.rbegin(), sorted.rend());
  double total = 0;
  for (const double e : sorted) total += e;
  std::printf("  where plain 256's error lies: worst");
  for (const double share : {0.05, 0.10, 0.25}) {
    double sum = 0;
    const auto n = static_cast<std::size_t>(share * double(sorted.size()));
    for (std::size_t i = 0; i < n; ++i) sum += sorted[i];
    std::printf(" %.0f %% of vertices: %.0f %%;", 100 * share, 100 * sum / total);
  }
  double m1 = 0, m2 = 0;
  for (std::size_t i = 0; i < e1.size(); ++i) m1 += e1[i], m2 += e2[i];
  m1 /= double(e1.size());
  m2 /= double(e2.size());
  double c = 0, v1 = 0, v2 = 0;
  for (std::size_t i = 0; i < e1.size(); ++i) {
    c += (e1[i] - m1) * (e2[i] - m2);
    v1 += (e1[i] - m1) * (e1[i] - m1);
    v2 += (e2[i] - m2) * (e2[i] - m2);
  }
  std::printf(" seeds 1 and 2 correlate at %.2f\n", c / std::sqrt(v1 * v2));
}

void bench(const std::string& name, const cs::TriangleMesh& mesh, double height_mm,
           const Options& options) {
  const Outcome reference =
      run(mesh, height_mm, {"reference", options.reference_rays, std::nullopt, std::nullopt},
          /*seed=*/12345);
  std::printf("\n%s at %g mm: %zu vertices; reference %d rays (%.1f s of AO)\n", name.c_str(),
              height_mm, reference.colors.size(), options.reference_rays, reference.ao_seconds);
  std::printf("  %-46s %12s %8s %8s %9s %8s %9s %8s\n", "case", "rays cast", "AO s", "x 256",
              "RMS 8-bit", "x 256", "printed", "x 256");
  std::vector<std::pair<Case, Outcome>> outcomes;
  for (const Case& c : cases()) outcomes.emplace_back(c, run(mesh, height_mm, c, /*seed=*/1));
  const Outcome* plain256 = nullptr;
  for (const auto& [c, o] : outcomes)
    if (c.name == "plain 256") plain256 = &o;
  const double base_seconds = plain256->ao_seconds;
  const double base_rms = rms_levels(plain256->colors, reference.colors);
  const cs::HeatDiffusion print(reference.mesh_mm);
  const double base_printed = printed_rms_levels(print, plain256->colors, reference.colors);
  for (const auto& [c, o] : outcomes) {
    const double rms = rms_levels(o.colors, reference.colors);
    const double printed = printed_rms_levels(print, o.colors, reference.colors);
    std::printf("  %-46s %12zu %8.2f %8.2f %9.3f %8.2f %9.3f %8.2f\n", c.name.c_str(), o.rays_cast,
                o.ao_seconds, o.ao_seconds / base_seconds, rms, rms / base_rms, printed,
                printed / base_printed);
  }
  error_concentration(mesh, height_mm, reference);
  std::fflush(stdout);
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    const auto value = [&](std::string_view key) -> std::optional<std::string> {
      if (a.substr(0, key.size()) == key) return std::string(a.substr(key.size()));
      return std::nullopt;
    };
    if (auto v = value("--threads=")) {
      o.threads = std::atoi(v->c_str());
    } else if (auto r = value("--reference-rays=")) {
      o.reference_rays = std::atoi(r->c_str());
    } else if (auto m = value("--mesh=")) {
      o.only = *m;
    } else {
      std::fprintf(stderr,
                   "usage: rays_bench [--threads=2] [--reference-rays=4096] "
                   "[--mesh=bunny|torus|sphere]\n");
      std::exit(2);
    }
  }
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  const Options options = parse(argc, argv);
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(options.threads));
  std::printf("rays_bench: %d threads; RMS of the final colour against the reference\n",
              options.threads);
  const auto wanted = [&](const char* name) {
    return options.only.empty() || options.only == name;
  };
  if (wanted("bunny")) {
    if (const auto bunny = cs::testing::load_bunny()) {
      bench("bunny", *bunny, 50.0, options);
    } else {
      std::printf("\nbunny skipped: ../shared/meshes/stanford-bunny.obj not found\n");
    }
  }
  if (wanted("torus"))
    bench("bumpy torus", cs::testing::make_bumpy_torus(30.0, 10.0, 400, 100, 1.5), 20.0, options);
  if (wanted("sphere"))
    bench("bumpy sphere", cs::testing::make_bumpy_sphere(25.0, 6, 1.0, 12.0), 50.0, options);
  return 0;
}
