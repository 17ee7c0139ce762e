// Shortened rays and adaptive sampling (issue 12), against answers worked out by hand.
//
// The ceiling: a point on the floor facing up under an infinite flat ceiling at height h (here
// a quad far wider than any ray reaches). A cosine-weighted direction at angle theta to the
// normal meets the ceiling at distance h / cos(theta), and sin^2(theta) is uniform on [0, 1]
// for cosine-weighted directions, so a ray of length L is stopped with probability
// P(cos(theta) >= h / L) = 1 - (h / L)^2. Under the uniform sky the accessibility is therefore
// (h / L)^2 for L > h, 1 for L <= h, and 0 for unbounded rays.

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "ao_test_support.h"
#include "engine/ao/ambient_occlusion.h"
#include "engine/base/errors.h"

namespace countershade {
namespace {

using testing::ao_options;
using testing::AoFixtureMesh;
using testing::rms_difference;

constexpr float kCeilingMm = 1.0f;

// A 200 mm square ceiling at z = kCeilingMm: every ray shorter than 100 mm that reaches its
// height meets it.
TriangleMesh ceiling() {
  TriangleMesh m;
  m.positions = {{-100, -100, kCeilingMm},
                 {100, -100, kCeilingMm},
                 {100, 100, kCeilingMm},
                 {-100, 100, kCeilingMm}};
  m.triangles = {{0, 2, 1}, {0, 3, 2}};
  return m;
}

struct UnderTheCeiling {
  AoFixtureMesh scene{ceiling()};
  std::vector<Vec3f> point{Vec3f{0, 0, 0}};
  std::vector<Vec3f> up{Vec3f{0, 0, 1}};

  // Rays start on the floor itself (a negligible offset), so that the ceiling is h away.
  Occlusion trace(AoOptions options) const {
    options.offset_fraction = 1e-9;
    return trace_occlusion(scene.scene, point, up, options);
  }
};

TEST(ShortRays, UnderACeilingSeeOnlyWhatIsNear) {
  const UnderTheCeiling c;
  AoOptions o = ao_options(4096);
  EXPECT_EQ(c.trace(o).accessibility[0], 0.0f);  // unbounded: the ceiling shuts the sky
  for (const double length : {0.5, 1.0}) {       // no ray reaches the ceiling
    o.max_distance = length;
    EXPECT_EQ(c.trace(o).accessibility[0], 1.0f) << length;
  }
  for (const double length : {1.25, 2.0, 4.0, 10.0}) {
    o.max_distance = length;
    const double expected = (kCeilingMm / length) * (kCeilingMm / length);
    EXPECT_NEAR(c.trace(o).accessibility[0], expected, 2e-3) << length;
  }
}

TEST(ShortRays, LongerThanTheSceneChangeNothing) {
  const AoFixtureMesh bumpy(testing::make_bumpy_sphere(1.0, 3, 0.1, 12.0));
  AoOptions bounded = ao_options(64, 3);
  bounded.max_distance = 100.0;  // the sphere is 2 across
  EXPECT_EQ(bumpy.ao(bounded), bumpy.ao(ao_options(64, 3)));
  bounded.max_distance = 0.0;
  EXPECT_THROW(bumpy.ao(bounded), Error);
}

AoOptions adaptive(int first, int cap, double error) {
  AoOptions o = ao_options(cap);
  o.adaptive = AdaptiveSampling{first, error};
  return o;
}

TEST(AdaptiveSampling, AddsNoRaysWhereTheFirstAllAgree) {
  // Open to the whole sky, or shut from it: every first ray agrees, so the spread is 0.
  const AoFixtureMesh plane(testing::make_plane(10.0, 8));
  const Occlusion open =
      trace_occlusion(plane.scene, plane.mesh.positions, plane.normals, adaptive(16, 1024, 1e-4));
  for (const float a : open.accessibility) ASSERT_EQ(a, 1.0f);
  EXPECT_EQ(open.rays_cast, plane.mesh.vertex_count() * 16);

  RaySceneOptions watertight;
  watertight.robust = true;
  const AoFixtureMesh inward(testing::make_icosphere(1.0, 2, /*inward=*/true), watertight);
  const Occlusion shut = trace_occlusion(inward.scene, inward.mesh.positions, inward.normals,
                                         adaptive(16, 1024, 1e-4));
  for (const float a : shut.accessibility) ASSERT_EQ(a, 0.0f);
  EXPECT_EQ(shut.rays_cast, inward.mesh.vertex_count() * 16);
}

TEST(AdaptiveSampling, GivesAVertexTheRaysItsSpreadAsksFor) {
  // Under the ceiling with rays of 2 mm, A = 1/4 and each ray is a coin of variance
  // A (1 - A) = 3/16. For a standard error of 0.03 that asks for 0.1875 / 0.0009 = 208 rays:
  // the smallest of 64 x 2^m above it is 256, as 64 first rays and 192 more.
  const UnderTheCeiling c;
  AoOptions o = adaptive(64, 1024, 0.03);
  o.max_distance = 2.0;
  Occlusion r = c.trace(o);
  EXPECT_EQ(r.rays_cast, 256u);
  EXPECT_NEAR(r.accessibility[0], 0.25, 0.01);
  // Asked for 0.001 it would need 187,500: it gets the cap.
  o.adaptive->standard_error = 0.001;
  r = c.trace(o);
  EXPECT_EQ(r.rays_cast, 1024u);
  EXPECT_NEAR(r.accessibility[0], 0.25, 3e-3);
  // Asked for 0.1, 19 rays would do: the first 64 stand.
  o.adaptive->standard_error = 0.1;
  EXPECT_EQ(c.trace(o).rays_cast, 64u);
  // A cap below the first doubling leaves the first pass alone.
  o = adaptive(64, 100, 0.001);
  o.max_distance = 2.0;
  EXPECT_EQ(c.trace(o).rays_cast, 64u);
}

TEST(AdaptiveSampling, ComesCloseToThePlainCapForFewerRays) {
  // On a bumpy sphere most of the surface sees the whole sky; the rays go to the valleys.
  const AoFixtureMesh bumpy(testing::make_bumpy_sphere(1.0, 4, 0.12, 10.0));
  const auto reference = bumpy.ao(ao_options(4096, 99));
  const double plain_64 = rms_difference(bumpy.ao(ao_options(64)), reference);
  const Occlusion adapted =
      trace_occlusion(bumpy.scene, bumpy.mesh.positions, bumpy.normals, adaptive(64, 1024, 0.01));
  const double adaptive_error = rms_difference(adapted.accessibility, reference);
  EXPECT_LT(adaptive_error, 0.6 * plain_64);
  EXPECT_LT(adapted.rays_cast, bumpy.mesh.vertex_count() * 1024);
  EXPECT_GT(adapted.rays_cast, bumpy.mesh.vertex_count() * 64);
}

TEST(AdaptiveSampling, DeterministicWhateverTheThreadsAndReportsProgressToTheEnd) {
  const AoFixtureMesh bumpy(testing::make_bumpy_sphere(1.0, 3, 0.1, 12.0));
  RunControl one, two;
  one.threads = 1;
  two.threads = 2;
  std::vector<double> seen;
  two.on_progress = [&](Stage, double fraction) { seen.push_back(fraction); };
  const auto a = bumpy.ao(adaptive(32, 512, 0.02), one);
  EXPECT_EQ(a, bumpy.ao(adaptive(32, 512, 0.02), two));
  ASSERT_GE(seen.size(), 3u);
  EXPECT_EQ(seen.front(), 0.0);
  EXPECT_EQ(seen.back(), 1.0);
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
}

TEST(AdaptiveSampling, BadOptionsThrow) {
  const AoFixtureMesh plane(testing::make_plane(10.0, 4));
  EXPECT_THROW(plane.ao(adaptive(128, 64, 0.01)), Error);  // first above the cap
  EXPECT_THROW(plane.ao(adaptive(0, 64, 0.01)), Error);
  EXPECT_THROW(plane.ao(adaptive(16, 64, 0.0)), Error);
  // The same checks where there is nothing to trace.
  const std::vector<Vec3f> none;
  EXPECT_THROW(trace_occlusion(plane.scene, none, none, adaptive(0, 64, 0.01)), Error);
  EXPECT_THROW(trace_occlusion(plane.scene, none, none, adaptive(16, 64, 0.0)), Error);
  EXPECT_EQ(trace_occlusion(plane.scene, none, none, adaptive(16, 64, 0.01)).rays_cast, 0u);
  // The plain listing of rays shows the first pass.
  const auto rays = ambient_occlusion_rays(plane.scene, plane.mesh.positions[0], plane.normals[0],
                                           0, adaptive(16, 64, 0.01));
  EXPECT_EQ(rays.size(), 16u);
}

}  // namespace
}  // namespace countershade
