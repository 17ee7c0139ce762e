// Timings of the geometry stages on a million-vertex mesh. Disabled by default (they are
// measurements, not checks); run with
//   ./build-geo/tests/geometry_tests --gtest_also_run_disabled_tests --gtest_filter='*Million*'

#include <chrono>
#include <cstdio>

#include <gtest/gtest.h>

#include "engine/geometry/prepare.h"
#include "engine/geometry/print_estimate.h"
#include "engine/geometry/print_size.h"
#include "engine/numerical/scattering.h"
#include "engine/shading/counter_shading.h"
#include "support/geometry_meshes.h"

namespace countershade {
namespace {

template <typename F>
double seconds(F&& f) {
  const auto start = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

TEST(GeometryTiming, DISABLED_StagesOnAMillionVertices) {
  // A 104 mm bumpy torus with 0.13 x 0.15 mm cells: a dense scan at print size.
  const TriangleMesh mesh = testing::make_bumpy_torus(40, 12, 2000, 500, 0.3);
  ASSERT_EQ(mesh.vertex_count(), 1'000'000u);

  PreparedMesh prepared;
  std::printf("prepare               %.3f s\n", seconds([&] { prepared = prepare_mesh(mesh); }));
  SizeRequest keep, turn;
  turn.orient = Orientation::min_height;
  Placement placement;
  std::printf("place (keep)          %.3f s\n",
              seconds([&] { placement = place_for_print(prepared.mesh.positions, keep); }));
  std::printf("place (min-height)    %.3f s\n",
              seconds([&] { place_for_print(prepared.mesh.positions, turn); }));
  TriangleMesh placed = prepared.mesh;
  for (Vec3f& p : placed.positions) p = placement.apply(p);
  std::printf("measure_part          %.3f s\n", seconds([&] { measure_part(placed); }));

  std::vector<float> ao(placed.vertex_count());
  for (std::size_t v = 0; v < ao.size(); ++v)
    ao[v] = 0.6f + 0.2f * std::sin(placed.positions[v].x) + 0.1f * ((v * 2654435761u) % 97) / 97.0f;
  std::vector<float> blurred;
  ScatteringOptions heat;
  std::printf("heat (setup + blur)   %.3f s at radius %.2f mm\n",
              seconds([&] { blurred = simulate_scattering(placed, prepared.adjacency, ao, heat); }),
              heat.radius_mm);
  const HeatDiffusion solver(placed, prepared.adjacency);
  for (const double radius : {0.25, 0.5, 1.0})
    std::printf("heat blur only        %.3f s at radius %.2f mm\n",
                seconds([&] { solver.blur(ao, radius); }), radius);
  std::printf("laplacian, 10 its     %.3f s\n",
              seconds([&] { laplacian_diffusion(prepared.adjacency, ao, 10); }));
  std::printf("counter_shade         %.3f s\n", seconds([&] { counter_shade(ao, blurred, {}); }));
}

}  // namespace
}  // namespace countershade
