// Ambient occlusion against the limit of this CPU, on the same mesh in one run:
//  1. raw Embree occlusion throughput for exactly the engine's rays, stored ahead, with no
//     bookkeeping (rtcOccluded16 packets of a vertex's bundle, rtcOccluded1M of the whole
//     bundle, rtcOccluded1 ray by ray), and for scenes built with other settings;
//  2. the engine's AO stage (ambient_occlusion()) on the same vertices, and its ratio to raw;
//  3. the engine on every vertex of the mesh;
//  4. quality at equal rays: RMS error of AO at 64 and 256 rays against a 4096-ray reference,
//     stratified against plain random directions.
// Meshes: a generated bumpy sphere of about a million vertices, and the Stanford bunny when
// the shared sample scans are there (COUNTERSHADE_SHARED_MESHES, overridable at run time by
// the environment variable of the same name).
//
//   build-ao/tests/benchmarks/ao_bench [--threads=N] [--rays=K] [google benchmark flags]

#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "engine/ao/ambient_occlusion.h"
#include "engine/ao/ao_test_support.h"
#include "engine/ao/detail/embree_ray.h"
#include "engine/ao/ray_scene.h"
#include "engine/base/thread_budget.h"
#include "engine/io/mesh_reader.h"
#include "support/test_meshes.h"

namespace countershade {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
// Vertices whose rays are stored for the raw runs: about 1M rays at 256 per vertex, spread
// evenly over the whole mesh so that the rays see all of it.
constexpr std::size_t kSampleVertices = 4096;

struct Config {
  int threads = 2;
  int rays = 256;
};
Config config;

struct BenchMesh {
  std::string name;
  TriangleMesh mesh;
  std::vector<Vec3f> normals;
  std::unique_ptr<RayScene> scene;
  // The sampled vertices, as the engine sees them when given only these points.
  std::vector<Vec3f> sample_positions, sample_normals;
};

std::filesystem::path shared_meshes() {
  if (const char* env = std::getenv("COUNTERSHADE_SHARED_MESHES")) return env;
  return COUNTERSHADE_SHARED_MESHES;
}

std::unique_ptr<BenchMesh> make_bench_mesh(std::string name, TriangleMesh mesh) {
  auto b = std::make_unique<BenchMesh>();
  b->name = std::move(name);
  b->mesh = std::move(mesh);
  b->normals = testing::area_weighted_normals(b->mesh);
  b->scene = std::make_unique<RayScene>(shared_ray_device(), b->mesh.positions, b->mesh.triangles);
  const std::size_t stride = std::max<std::size_t>(1, b->mesh.vertex_count() / kSampleVertices);
  for (std::size_t v = 0; v < b->mesh.vertex_count(); v += stride) {
    b->sample_positions.push_back(b->mesh.positions[v]);
    b->sample_normals.push_back(b->normals[v]);
  }
  return b;
}

AoOptions ao_options(int rays = config.rays, std::uint64_t seed = 1,
                     SampleSequence sequence = SampleSequence::stratified) {
  return testing::ao_options(rays, seed, sequence);
}

RunControl run_control() {
  RunControl c;
  c.threads = config.threads;
  return c;
}

// A packet's valid mask, aligned as Embree loads it (like the packet itself).
template <std::size_t N>
struct alignas(4 * N) ValidMask {
  std::array<int, N> lanes;
};

// The engine's rays for the sampled vertices, in the layouts Embree takes.
struct StoredRays {
  std::vector<RTCRay16> packets;
  std::vector<ValidMask<16>> valid;
  std::vector<std::size_t> first_packet;  // per vertex, and one past the end
  std::vector<RTCRay8> packets8;
  std::vector<ValidMask<8>> valid8;
  std::vector<std::size_t> first_packet8;
  std::vector<RTCRay> single;
  std::vector<std::size_t> first_single;
  std::size_t count = 0;
};

// A vertex's rays as packets of N (RTCRay16 or RTCRay8), the tail lanes marked invalid.
template <std::size_t N, typename Packet>
void store_packets(const std::vector<AoRay>& rays, std::vector<Packet>& packets,
                   std::vector<ValidMask<N>>& valid_masks) {
  for (std::size_t base = 0; base < rays.size(); base += N) {
    Packet& p = packets.emplace_back();
    std::array<int, N>& valid = valid_masks.emplace_back().lanes;
    std::memset(&p, 0, sizeof p);
    for (std::size_t l = 0; l < N; ++l) {
      valid[l] = base + l < rays.size() ? -1 : 0;
      const AoRay& r = rays[std::min(base + l, rays.size() - 1)];
      p.org_x[l] = r.origin.x, p.org_y[l] = r.origin.y, p.org_z[l] = r.origin.z;
      p.dir_x[l] = r.direction.x, p.dir_y[l] = r.direction.y, p.dir_z[l] = r.direction.z;
      p.tnear[l] = r.tnear, p.tfar[l] = r.tfar, p.mask[l] = ~0u;
    }
  }
}

StoredRays store_rays(const BenchMesh& m, const RayScene& scene) {
  StoredRays s;
  const AoOptions options = ao_options();
  for (std::size_t i = 0; i < m.sample_positions.size(); ++i) {
    const auto rays =
        ambient_occlusion_rays(scene, m.sample_positions[i], m.sample_normals[i], i, options);
    s.first_packet.push_back(s.packets.size());
    s.first_single.push_back(s.single.size());
    store_packets(rays, s.packets, s.valid);
    s.first_packet8.push_back(s.packets8.size());
    store_packets(rays, s.packets8, s.valid8);
    for (const AoRay& r : rays) {
      s.single.push_back(make_occlusion_ray(r.origin, r.direction, r.tnear, r.tfar));
    }
    s.count += rays.size();
  }
  s.first_packet.push_back(s.packets.size());
  s.first_packet8.push_back(s.packets8.size());
  s.first_single.push_back(s.single.size());
  return s;
}

enum class RawKind { packet16, packet8, stream16M, stream1M, single1 };

// One pass over the stored rays, parallel over vertices like the engine; returns the hits.
// The only work besides Embree's is restoring tfar, which a hit sets to -inf.
std::size_t trace_stored(RTCScene scene, StoredRays& s, RawKind kind,
                         RTCIntersectContextFlags flags, bool flush_denormals) {
  return with_thread_budget(config.threads, [&] {
    return tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, s.first_packet.size() - 1, 16), std::size_t{0},
        [&](const tbb::blocked_range<std::size_t>& range, std::size_t hits) {
          std::optional<FlushDenormals> flush;
          if (flush_denormals) flush.emplace();
          RTCIntersectContext context;
          rtcInitIntersectContext(&context);
          context.flags = flags;
          for (std::size_t v = range.begin(); v != range.end(); ++v) {
            if (kind == RawKind::packet8) {
              for (std::size_t p = s.first_packet8[v]; p != s.first_packet8[v + 1]; ++p) {
                RTCRay8& ray = s.packets8[p];
                for (int l = 0; l < 8; ++l) ray.tfar[l] = kInf;
                rtcOccluded8(s.valid8[p].lanes.data(), scene, &context, &ray);
                for (int l = 0; l < 8; ++l) hits += ray.tfar[l] < 0.0f;
              }
            } else if (kind == RawKind::stream16M) {
              // The vertex's packets as one SOA stream; Embree skips rays with tfar < tnear
              // (the tail lanes) and sorts the rest by octant.
              const std::size_t first = s.first_packet[v], n = s.first_packet[v + 1] - first;
              for (std::size_t p = first; p != first + n; ++p) {
                for (int l = 0; l < 16; ++l)
                  s.packets[p].tfar[l] = s.valid[p].lanes[l] ? kInf : -kInf;
              }
              rtcOccludedNM(scene, &context, reinterpret_cast<RTCRayN*>(&s.packets[first]), 16,
                            static_cast<unsigned>(n), sizeof(RTCRay16));
              for (std::size_t p = first; p != first + n; ++p) {
                for (int l = 0; l < 16; ++l)
                  hits += s.valid[p].lanes[l] && s.packets[p].tfar[l] < 0.0f;
              }
            } else if (kind == RawKind::packet16) {
              for (std::size_t p = s.first_packet[v]; p != s.first_packet[v + 1]; ++p) {
                RTCRay16& ray = s.packets[p];
                for (int l = 0; l < 16; ++l) ray.tfar[l] = kInf;
                rtcOccluded16(s.valid[p].lanes.data(), scene, &context, &ray);
                for (int l = 0; l < 16; ++l) hits += ray.tfar[l] < 0.0f;
              }
            } else {
              RTCRay* first = s.single.data() + s.first_single[v];
              const std::size_t n = s.first_single[v + 1] - s.first_single[v];
              for (std::size_t i = 0; i < n; ++i) first[i].tfar = kInf;
              if (kind == RawKind::stream1M) {
                rtcOccluded1M(scene, &context, first, static_cast<unsigned>(n), sizeof(RTCRay));
              } else {
                for (std::size_t i = 0; i < n; ++i) rtcOccluded1(scene, &context, first + i);
              }
              for (std::size_t i = 0; i < n; ++i) hits += first[i].tfar < 0.0f;
            }
          }
          return hits;
        },
        std::plus<>());
  });
}

// Figures gathered for the summary table printed after the benchmarks.
struct Summary {
  std::map<std::string, double> rays_per_s, rays_per_cpu_s;  // "mesh/kind"
  std::vector<std::string> order;
  // Paired runs: per mesh, (pass, best rays/s, best rays/cpu-s) in the order run.
  std::map<std::string, std::vector<std::tuple<std::string, double, double>>> paired;
  void record_paired(const std::string& mesh, const std::string& pass, double per_s,
                     double per_cpu_s) {
    paired[mesh].emplace_back(pass, per_s, per_cpu_s);
  }
  std::map<std::string, std::array<double, 4>> quality;  // strat64, random64, strat256, random256
  std::map<std::string, std::string> notes;
  // Keeps the best of repeated runs (--benchmark_repetitions): on a shared machine the
  // fastest run is the one least disturbed by other work.
  void record(const std::string& key, double per_s, double per_cpu_s) {
    if (!rays_per_s.count(key)) order.push_back(key);
    rays_per_s[key] = std::max(rays_per_s[key], per_s);
    rays_per_cpu_s[key] = std::max(rays_per_cpu_s[key], per_cpu_s);
  }
};
Summary summary;

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// CPU time of the whole process (every thread): rays per CPU second compare fairly even when
// other work shares the machine, where wall-clock rates do not.
double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// Wall and CPU time of the timed parts of a benchmark.
struct Stopwatch {
  double wall = 0, cpu = 0;
  template <typename F>
  void time(F&& f) {
    const auto start = std::chrono::steady_clock::now();
    const double cpu_start = process_cpu_seconds();
    f();
    cpu += process_cpu_seconds() - cpu_start;
    wall += seconds_since(start);
  }
};

void report_rate(benchmark::State& state, const std::string& key, double rays,
                 const Stopwatch& clock) {
  const double rate = rays / clock.wall;
  state.counters["Mrays_per_s"] = benchmark::Counter(rate / 1e6);
  state.counters["Mrays_per_cpu_s"] = benchmark::Counter(rays / clock.cpu / 1e6);
  summary.record(key, rate, rays / clock.cpu);
}

// One way of tracing the stored rays.
struct RawCase {
  std::string label;
  RawKind kind = RawKind::packet16;
  RTCIntersectContextFlags flags = RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
  bool flush_denormals = true;  // as the engine does
};

void bm_raw(benchmark::State& state, BenchMesh* m, const RawCase& c) {
  StoredRays stored = store_rays(*m, *m->scene);
  double rays = 0;
  Stopwatch clock;
  std::size_t hits = 0;
  for (auto _ : state) {
    clock.time([&] {
      hits = trace_stored(m->scene->handle(), stored, c.kind, c.flags, c.flush_denormals);
    });
    rays += static_cast<double>(stored.count);
  }
  state.counters["occluded_share"] = static_cast<double>(hits) / static_cast<double>(stored.count);
  report_rate(state, m->name + "/" + c.label, rays, clock);
}

std::vector<float> engine_pass(const BenchMesh& m, bool all_vertices, AoOptions::Tracing tracing) {
  AoOptions options = ao_options();
  options.tracing = tracing;
  return ambient_occlusion(*m.scene, all_vertices ? m.mesh.positions : m.sample_positions,
                           all_vertices ? m.normals : m.sample_normals, options, run_control());
}

void bm_engine(benchmark::State& state, BenchMesh* m, bool all_vertices,
               AoOptions::Tracing tracing) {
  const double rays_per_pass =
      static_cast<double>(all_vertices ? m->mesh.vertex_count() : m->sample_positions.size()) *
      config.rays;
  double rays = 0;
  Stopwatch clock;
  for (auto _ : state) {
    clock.time([&] { benchmark::DoNotOptimize(engine_pass(*m, all_vertices, tracing)); });
    rays += rays_per_pass;
  }
  const char* how = tracing == AoOptions::Tracing::stream ? "" : ", rtcOccluded16 packets";
  report_rate(state, m->name + (all_vertices ? "/engine, every vertex" : "/engine") + how, rays,
              clock);
}

// Raw and engine passes over the same rays taken in turns, so that all of them share the
// machine's conditions (other jobs, clock changes) alike: the fair comparison on a busy
// machine, for the entry points, the scene's build settings and the engine.
void bm_paired(benchmark::State& state, BenchMesh* m) {
  StoredRays stored = store_rays(*m, *m->scene);
  const double rays = static_cast<double>(stored.count);
  // Each setting's build, timed in turns too (best CPU time of two).
  const auto build = [&](RaySceneOptions::Quality quality, bool robust, const char* counter) {
    RaySceneOptions o;
    o.quality = quality;
    o.robust = robust;
    std::unique_ptr<RayScene> scene;
    double best = 1e30;
    for (int i = 0; i < 2; ++i) {
      const double start = process_cpu_seconds();
      scene =
          std::make_unique<RayScene>(shared_ray_device(), m->mesh.positions, m->mesh.triangles, o);
      best = std::min(best, process_cpu_seconds() - start);
    }
    state.counters[counter] = best;
    return scene;
  };
  const auto medium = build(RaySceneOptions::Quality::medium, false, "build_cpu_s_medium");
  const auto high = build(RaySceneOptions::Quality::high, false, "build_cpu_s_high");
  const auto robust = build(RaySceneOptions::Quality::medium, true, "build_cpu_s_robust");
  const auto incoherent = RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
  const auto raw = [&](const RayScene& scene, RawKind kind, bool flush) {
    return [&, kind, flush] { trace_stored(scene.handle(), stored, kind, incoherent, flush); };
  };
  // The first two trace the engine's own (default) scene.
  const std::vector<std::pair<std::string, std::function<void()>>> passes{
      {"raw rtcOccluded16", raw(*m->scene, RawKind::packet16, true)},
      {"raw rtcOccluded1M", raw(*m->scene, RawKind::stream1M, true)},
      {"engine", [&] { engine_pass(*m, false, AoOptions::Tracing::stream); }},
      {"engine, rtcOccluded16 packets",
       [&] { engine_pass(*m, false, AoOptions::Tracing::packets); }},
      {"raw rtcOccluded1M, no FTZ/DAZ", raw(*m->scene, RawKind::stream1M, false)},
      {"raw rtcOccluded1M, MEDIUM (rebuilt)", raw(*medium, RawKind::stream1M, true)},
      {"raw rtcOccluded1M, HIGH build", raw(*high, RawKind::stream1M, true)},
      {"raw rtcOccluded1M, ROBUST scene", raw(*robust, RawKind::stream1M, true)},
  };
  std::vector<double> best_wall(passes.size(), 1e30), best_cpu(passes.size(), 1e30);
  for (auto _ : state) {
    for (std::size_t i = 0; i < passes.size(); ++i) {
      Stopwatch one;
      one.time(passes[i].second);
      best_wall[i] = std::min(best_wall[i], one.wall);
      best_cpu[i] = std::min(best_cpu[i], one.cpu);
    }
  }
  for (std::size_t i = 0; i < passes.size(); ++i) {
    summary.record_paired(m->name, passes[i].first, rays / best_wall[i], rays / best_cpu[i]);
  }
  // The limit is the faster raw entry point on the engine's scene; the engine is held to it.
  const double raw_wall = std::min(best_wall[0], best_wall[1]);
  const double raw_cpu = std::min(best_cpu[0], best_cpu[1]);
  state.counters["raw_Mrays_per_s"] = rays / raw_wall / 1e6;
  state.counters["engine_Mrays_per_s"] = rays / best_wall[2] / 1e6;
  state.counters["engine_vs_raw"] = raw_wall / best_wall[2];
  state.counters["engine_vs_raw_cpu"] = raw_cpu / best_cpu[2];
}

void bm_quality(benchmark::State& state, BenchMesh* m) {
  std::array<double, 4> rms{};
  for (auto _ : state) {
    // The reference uses its own seed so that its errors are independent of the estimates'.
    const auto reference = ambient_occlusion(*m->scene, m->mesh.positions, m->normals,
                                             ao_options(4096, 1000), run_control());
    int slot = 0;
    for (const int rays : {64, 256}) {
      for (const auto seq : {SampleSequence::stratified, SampleSequence::random}) {
        const auto ao = ambient_occlusion(*m->scene, m->mesh.positions, m->normals,
                                          ao_options(rays, 1, seq), run_control());
        rms[slot++] = testing::rms_difference(ao, reference);
      }
    }
  }
  state.counters["rms_strat_64"] = rms[0];
  state.counters["rms_random_64"] = rms[1];
  state.counters["rms_strat_256"] = rms[2];
  state.counters["rms_random_256"] = rms[3];
  summary.quality[m->name] = rms;
}

void register_mesh(BenchMesh* m, bool quality) {
  const std::string tag = "/" + m->name + "/threads:" + std::to_string(config.threads) +
                          "/rays:" + std::to_string(config.rays);
  const auto raw = [&](const char* name, RawCase c) {
    benchmark::RegisterBenchmark((std::string(name) + tag).c_str(), bm_raw, m, c)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  };
  const auto variant = [](const char* label, auto adjust) {
    RawCase c;
    c.label = label;
    adjust(c);
    return c;
  };
  const auto same = [](RawCase&) {};
  raw("BM_Raw_rtcOccluded16", variant("raw rtcOccluded16", same));
  raw("BM_Raw_rtcOccluded8",
      variant("raw rtcOccluded8", [](RawCase& c) { c.kind = RawKind::packet8; }));
  raw("BM_Raw_rtcOccludedNM",
      variant("raw rtcOccludedNM, N=16", [](RawCase& c) { c.kind = RawKind::stream16M; }));
  raw("BM_Raw_rtcOccluded1M",
      variant("raw rtcOccluded1M", [](RawCase& c) { c.kind = RawKind::stream1M; }));
  raw("BM_Raw_rtcOccluded1",
      variant("raw rtcOccluded1", [](RawCase& c) { c.kind = RawKind::single1; }));
  raw("BM_Raw_rtcOccluded16_coherent", variant("raw rtcOccluded16, coherent flag", [](RawCase& c) {
        c.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
      }));
  const auto stream = AoOptions::Tracing::stream, packets = AoOptions::Tracing::packets;
  benchmark::RegisterBenchmark(("BM_Engine_AO" + tag).c_str(), bm_engine, m, false, stream)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  benchmark::RegisterBenchmark(("BM_Engine_AO_packets" + tag).c_str(), bm_engine, m, false, packets)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  benchmark::RegisterBenchmark(("BM_Engine_AO_every_vertex" + tag).c_str(), bm_engine, m, true,
                               stream)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime()
      ->Iterations(1);
  benchmark::RegisterBenchmark(("BM_Paired_raw_and_engine" + tag).c_str(), bm_paired, m)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime()
      ->Iterations(5);
  if (quality) {
    benchmark::RegisterBenchmark(("BM_AO_quality/" + m->name).c_str(), bm_quality, m)
        ->Unit(benchmark::kSecond)
        ->UseRealTime()
        ->Iterations(1);
  }
}

void print_summary(const std::vector<std::unique_ptr<BenchMesh>>& meshes) {
  std::printf("\nAmbient occlusion, %d rays per vertex, %d threads (rays/s, Embree %s)\n",
              config.rays, config.threads, RTC_VERSION_STRING);
  for (const auto& m : meshes) {
    std::printf("\n%s: %zu vertices, %zu triangles, %zu sampled vertices for the raw runs\n",
                m->name.c_str(), m->mesh.vertex_count(), m->mesh.triangle_count(),
                m->sample_positions.size());
    const std::string raw = m->name + "/raw rtcOccluded16";
    const bool has_raw = summary.rays_per_s.count(raw) > 0;
    std::printf("  %-36s %14s %14s %10s %10s\n", "", "M rays/s", "M rays/cpu-s", "% raw16",
                "% raw16 cpu");
    for (const auto& key : summary.order) {
      if (key.rfind(m->name + "/", 0) != 0) continue;
      const double rate = summary.rays_per_s[key], cpu_rate = summary.rays_per_cpu_s[key];
      std::printf("  %-36s %14.2f %14.2f", key.substr(m->name.size() + 1).c_str(), rate / 1e6,
                  cpu_rate / 1e6);
      if (has_raw) {
        std::printf(" %10.1f %10.1f", 100.0 * rate / summary.rays_per_s[raw],
                    100.0 * cpu_rate / summary.rays_per_cpu_s[raw]);
      }
      std::printf("\n");
    }
  }
  for (const auto& [name, rows] : summary.paired) {
    std::printf("\n%s, paired (passes over the same rays taken in turns, best of each):\n",
                name.c_str());
    const double raw = std::max(std::get<1>(rows[0]), std::get<1>(rows[1]));
    const double raw_cpu = std::max(std::get<2>(rows[0]), std::get<2>(rows[1]));
    std::printf("  %-36s %14s %14s %10s %10s\n", "", "M rays/s", "M rays/cpu-s", "% raw",
                "% raw cpu");
    for (const auto& [pass, per_s, per_cpu_s] : rows) {
      std::printf("  %-36s %14.2f %14.2f %10.1f %10.1f\n", pass.c_str(), per_s / 1e6,
                  per_cpu_s / 1e6, 100.0 * per_s / raw, 100.0 * per_cpu_s / raw_cpu);
    }
    std::printf("  (%% raw: against the faster raw entry point)\n");
  }
  for (const auto& [name, q] : summary.quality) {
    std::printf("\nAO quality on %s: RMS error against a 4096-ray reference\n", name.c_str());
    std::printf("  %-6s %12s %12s %8s\n", "rays", "stratified", "random", "ratio");
    std::printf("  %-6d %12.5f %12.5f %8.2f\n", 64, q[0], q[1], q[1] / q[0]);
    std::printf("  %-6d %12.5f %12.5f %8.2f\n", 256, q[2], q[3], q[3] / q[2]);
    std::printf("  error falls %.2fx from 64 to 256 rays stratified, %.2fx random (random: 2x)\n",
                q[0] / q[2], q[1] / q[3]);
  }
  for (const auto& [name, note] : summary.notes)
    std::printf("\n%s: %s\n", name.c_str(), note.c_str());
}

}  // namespace
}  // namespace countershade

int main(int argc, char** argv) {
  using namespace countershade;
  // Our own flags first; the rest goes to Google Benchmark.
  std::vector<char*> rest{argv[0]};
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--threads=", 10) == 0) {
      config.threads = std::atoi(argv[i] + 10);
    } else if (std::strncmp(argv[i], "--rays=", 7) == 0) {
      config.rays = std::atoi(argv[i] + 7);
    } else {
      rest.push_back(argv[i]);
    }
  }
  int rest_count = static_cast<int>(rest.size());
  benchmark::Initialize(&rest_count, rest.data());

  std::vector<std::unique_ptr<BenchMesh>> meshes;
  // About a million vertices: 6 * 408^2 cube-sphere grid points, with fine bumps.
  meshes.push_back(
      make_bench_mesh("bumpy_sphere_1M", testing::make_bumpy_cube_sphere(1.0, 408, 0.02, 60.0)));
  register_mesh(meshes.back().get(), false);
  const auto bunny = shared_meshes() / "stanford-bunny.obj";
  if (std::filesystem::exists(bunny)) {
    meshes.push_back(make_bench_mesh("bunny", read_mesh(bunny).mesh));
    register_mesh(meshes.back().get(), true);
  } else {
    summary.notes["bunny"] = "skipped: " + bunny.string() + " not found";
  }

  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  print_summary(meshes);
  return 0;
}
