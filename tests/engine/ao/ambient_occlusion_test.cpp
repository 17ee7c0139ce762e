// Known answers and invariants of per-vertex ambient occlusion (accessibility, 1 = fully lit).

#include "engine/ao/ambient_occlusion.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stop_token>
#include <utility>
#include <vector>

#include "ao_test_support.h"
#include "engine/base/errors.h"

namespace countershade {
namespace {

using testing::ao_options;
using testing::AoFixtureMesh;
using testing::binomial_sigma;
using testing::rms_difference;

Lighting directional_light(Vec3f direction, double spread_deg) {
  Lighting l;
  l.model = Lighting::Model::directional;
  l.direction = direction;
  l.spread_deg = spread_deg;
  return l;
}

TEST(AmbientOcclusion, OpenPlaneIsExactlyOne) {
  const AoFixtureMesh plane(testing::make_plane(10.0, 16));
  for (const int rays : {1, 37, 256}) {
    for (const auto seq : {SampleSequence::stratified, SampleSequence::random}) {
      for (const float a : plane.ao(ao_options(rays, 3, seq))) ASSERT_EQ(a, 1.0f) << rays;
    }
  }
}

TEST(AmbientOcclusion, ConvexSphereIsOneAndInwardSphereIsZero) {
  // A convex polyhedron never occludes its own vertices' hemispheres; seen from inside, a
  // closed surface blocks every ray.
  const AoFixtureMesh outward(testing::make_icosphere(1.0, 3));
  for (const float a : outward.ao(ao_options(64))) ASSERT_EQ(a, 1.0f);
  RaySceneOptions watertight;
  watertight.robust = true;
  const AoFixtureMesh inward(testing::make_icosphere(1.0, 3, /*inward=*/true), watertight);
  for (const float a : inward.ao(ao_options(64))) ASSERT_EQ(a, 0.0f);
}

TEST(AmbientOcclusion, DefaultSceneLeaksAlmostNoRays) {
  // Without RTC_SCENE_FLAG_ROBUST a ray may slip through an edge; the default accepts about
  // one in a million. Allow 1e-5 here: a leak rate ten times that is a regression.
  TriangleMesh inside = testing::make_bumpy_sphere(1.0, 5, 0.05, 20.0);
  for (auto& t : inside.triangles) std::swap(t[1], t[2]);
  const AoFixtureMesh inward(std::move(inside));
  const auto ao = inward.ao(ao_options(64));
  double escaped = 0;
  for (const float a : ao) escaped += a;  // each leaked ray adds 1/64 to its vertex
  EXPECT_LT(escaped / ao.size(), 1e-5);
}

TEST(AmbientOcclusion, PitBottomSeesItsOpening) {
  // The bottom centre of a pit of radius r, depth h sees the sky through a cone of half-angle
  // atan(r / h), whose cosine-weighted share of the hemisphere is sin^2(atan(r / h)). (The
  // 256-gon opening is smaller than the circle by a relative 8e-5, far inside the tolerance.)
  constexpr int kRays = 4096;
  for (const double depth : {0.5, 1.0, 2.0}) {
    const double radius = 1.0;
    const AoFixtureMesh pit(testing::make_plate_with_pit(8.0, radius, depth, 256, 8));
    const std::size_t centre = testing::nearest_vertex(pit.mesh, Vec3f{0.0f, 0.0f, float(-depth)});
    ASSERT_EQ(pit.mesh.positions[centre], (Vec3f{0.0f, 0.0f, float(-depth)}));
    const double expected = std::pow(std::sin(std::atan(radius / depth)), 2);
    const double sigma = binomial_sigma(expected, kRays);
    double squares = 0;
    constexpr int kSeeds = 8;
    for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
      const double a = pit.ao_at(centre, ao_options(kRays, seed));
      // The lattice's radial strata each hold 1/k of the cosine-weighted measure, and the
      // opening is round, so only the stratum through its rim can be counted wrong: the error
      // is at most 1/k (plus the polygon's 2e-5), far below the 4 sigma of independent rays.
      EXPECT_NEAR(a, expected, 1.0 / kRays + 1e-4) << "depth " << depth << " seed " << seed;
      squares += (a - expected) * (a - expected);
    }
    EXPECT_LT(std::sqrt(squares / kSeeds), 0.1 * sigma) << "depth " << depth;
  }
}

TEST(AmbientOcclusion, FloorAtTheFootOfAWallIsHalfLit) {
  constexpr int kRays = 4096;
  const AoFixtureMesh scene(testing::make_floor_and_wall(10.0, 32));
  // The floor stops 1e-4 * 10 mm short of the wall: its foot vertex is not inside the wall.
  const std::size_t foot = testing::nearest_vertex(scene.mesh, Vec3f{-1e-3f, 0.0f, 0.0f});
  ASSERT_EQ(scene.mesh.positions[foot], (Vec3f{-1e-3f, 0.0f, 0.0f}));
  ASSERT_EQ(scene.normals[foot], (Vec3f{0.0f, 0.0f, 1.0f}));
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    // Rays around the wall's edges add a share of the order of gap / side = 1e-4.
    EXPECT_NEAR(scene.ao_at(foot, ao_options(kRays, seed)), 0.5, 4 * binomial_sigma(0.5, kRays));
  }
}

// AO of a bumpy sphere: varied values, and the 4096-ray reference with another seed.
class AoConvergence : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    mesh_ = new AoFixtureMesh(testing::make_bumpy_sphere(1.0, 4, 0.12, 14.0));
    reference_ = new std::vector<float>(mesh_->ao(ao_options(4096, 1000)));
  }
  static void TearDownTestSuite() {
    delete reference_;
    delete mesh_;
  }
  static double rms(int rays, SampleSequence sequence) {
    // Pooled over seeds, so that one lucky seed cannot decide.
    double squares = 0;
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      const double e = rms_difference(mesh_->ao(ao_options(rays, seed, sequence)), *reference_);
      squares += e * e;
    }
    return std::sqrt(squares / 3);
  }
  static inline AoFixtureMesh* mesh_ = nullptr;
  static inline std::vector<float>* reference_ = nullptr;
};

TEST_F(AoConvergence, ReferenceHasVariedValues) {
  const auto [lo, hi] = std::minmax_element(reference_->begin(), reference_->end());
  EXPECT_LT(*lo, 0.6f);
  EXPECT_EQ(*hi, 1.0f);
}

TEST_F(AoConvergence, ErrorShrinksAsRaysGrow) {
  for (const auto seq : {SampleSequence::stratified, SampleSequence::random}) {
    const double e16 = rms(16, seq), e64 = rms(64, seq), e256 = rms(256, seq);
    // Independent rays halve the error for 4x the rays; demand at least 1.5x per step.
    EXPECT_LT(e64, e16 / 1.5) << (seq == SampleSequence::random ? "random" : "stratified");
    EXPECT_LT(e256, e64 / 1.5) << (seq == SampleSequence::random ? "random" : "stratified");
  }
}

TEST_F(AoConvergence, StratifiedBeatsRandomAtEqualRays) {
  for (const int rays : {16, 64, 256}) {
    const double strat = rms(rays, SampleSequence::stratified);
    const double random = rms(rays, SampleSequence::random);
    EXPECT_LT(strat, 0.6 * random) << rays << " rays: " << strat << " vs " << random;
  }
}

TEST(AmbientOcclusion, DeterministicForASeedWhateverTheThreads) {
  const AoFixtureMesh bumpy(testing::make_bumpy_sphere(1.0, 3, 0.1, 12.0));
  RunControl one, two, four;
  one.threads = 1;
  two.threads = 2;
  four.threads = 4;
  for (const auto seq : {SampleSequence::stratified, SampleSequence::random}) {
    const auto a = bumpy.ao(ao_options(64, 7, seq), one);
    EXPECT_EQ(a, bumpy.ao(ao_options(64, 7, seq), two));
    EXPECT_EQ(a, bumpy.ao(ao_options(64, 7, seq), four));
    EXPECT_NE(a, bumpy.ao(ao_options(64, 8, seq), two));
  }
}

TEST(AmbientOcclusion, StopTokenCancels) {
  const AoFixtureMesh bumpy(testing::make_bumpy_sphere(1.0, 4, 0.1, 12.0));
  std::stop_source before;
  before.request_stop();
  RunControl control;
  control.stop = before.get_token();
  EXPECT_THROW(bumpy.ao(ao_options(64), control), Canceled);

  // A stop requested part-way is honoured within a few thousand rays.
  std::stop_source during;
  RunControl midway;
  midway.stop = during.get_token();
  double last = 0;
  midway.on_progress = [&](Stage, double fraction) {
    last = fraction;
    if (fraction > 0.1) during.request_stop();
  };
  EXPECT_THROW(bumpy.ao(ao_options(256), midway), Canceled);
  EXPECT_LT(last, 0.5);
}

TEST(AmbientOcclusion, ReportsProgressInOrderToCompletion) {
  const AoFixtureMesh bumpy(testing::make_bumpy_sphere(1.0, 3, 0.1, 12.0));
  RunControl control;
  std::vector<double> seen;
  control.on_progress = [&](Stage stage, double fraction) {
    EXPECT_EQ(stage, Stage::ambient_occlusion);
    seen.push_back(fraction);
  };
  bumpy.ao(ao_options(64), control);
  ASSERT_GE(seen.size(), 3u);
  EXPECT_EQ(seen.front(), 0.0);
  EXPECT_EQ(seen.back(), 1.0);
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
}

TEST(AmbientOcclusion, TopLightingOnPlanes) {
  AoOptions o = ao_options(1024);
  o.lighting.model = Lighting::Model::top;
  const AoFixtureMesh plane(testing::make_plane(10.0, 8));
  for (const float a : plane.ao(o)) ASSERT_EQ(a, 1.0f);
  // The same plane seen as facing down gets no light; facing sideways, 1/pi of it.
  const std::vector<Vec3f> down(plane.mesh.vertex_count(), Vec3f{0.0f, 0.0f, -1.0f});
  const std::vector<Vec3f> side(plane.mesh.vertex_count(), Vec3f{-0.6f, 0.8f, 0.0f});
  const auto p = std::span(plane.mesh.positions).subspan(0, 1);
  EXPECT_EQ(ambient_occlusion(plane.scene, p, std::span(down).first(1), o)[0], 0.0f);
  // A point in the air beside nothing: the plane lies below its rays' start.
  const std::vector<Vec3f> above{Vec3f{0.0f, 0.0f, 1.0f}};
  EXPECT_NEAR(ambient_occlusion(plane.scene, above, std::span(side).first(1), o)[0],
              1.0 / std::numbers::pi, 2e-3);
}

TEST(AmbientOcclusion, MixedSkyIsTheSharesOfUniformAndTopOnTheSameRays) {
  // The mixed estimator reuses the uniform rays and weighs each by both skies, so it is the
  // two estimators' weighted sum vertex by vertex (to float rounding), not merely on average.
  const AoFixtureMesh bumpy(testing::make_bumpy_sphere(1.0, 4, 0.2, 10.0));
  AoOptions uniform = ao_options(128, 9);
  AoOptions top = uniform;
  top.lighting.model = Lighting::Model::top;
  const auto a_uniform = bumpy.ao(uniform);
  const auto a_top = bumpy.ao(top);
  for (const double share : {0.0, 0.3, 0.5, 1.0}) {
    AoOptions mixed = uniform;
    mixed.lighting.model = Lighting::Model::mixed;
    mixed.lighting.top_share = share;
    const auto a = bumpy.ao(mixed);
    for (std::size_t v = 0; v < a.size(); ++v) {
      ASSERT_NEAR(a[v], (1 - share) * a_uniform[v] + share * a_top[v], 2e-6) << v << " " << share;
    }
  }
}

TEST(AmbientOcclusion, MixedSkyOnPlanes) {
  AoOptions o = ao_options(1024);
  o.lighting.model = Lighting::Model::mixed;
  o.lighting.top_share = 0.4;
  const AoFixtureMesh plane(testing::make_plane(10.0, 8));
  for (const float a : plane.ao(o)) ASSERT_NEAR(a, 1.0f, 1e-6f);
  // Facing sideways, away from the plane: all of the uniform part, 1/pi of the part from
  // above.
  const std::vector<Vec3f> beside{Vec3f{100.0f, 0.0f, 0.0f}};
  const std::vector<Vec3f> away{Vec3f{1.0f, 0.0f, 0.0f}};
  EXPECT_NEAR(ambient_occlusion(plane.scene, beside, away, o)[0], 0.6 + 0.4 / std::numbers::pi,
              2e-3);
  o.lighting.top_share = 1.5;
  EXPECT_THROW(plane.ao(o), Error);
}

TEST(AmbientOcclusion, DirectionalLightGivesTheCosine) {
  const AoFixtureMesh plane(testing::make_plane(10.0, 8));
  for (const double angle_deg : {0.0, 20.0, 40.0, 60.0}) {
    const double t = angle_deg * std::numbers::pi / 180.0;
    AoOptions o = ao_options(256);
    o.lighting = directional_light(Vec3f{float(std::sin(t)), 0.0f, float(std::cos(t))}, 20.0);
    for (const float a : plane.ao(o)) ASSERT_NEAR(a, std::cos(t), 2e-3) << angle_deg;
  }
  AoOptions below = ao_options(64);
  below.lighting = directional_light(Vec3f{0.0f, 0.3f, -1.0f}, 10.0);
  for (const float a : plane.ao(below)) ASSERT_EQ(a, 0.0f);
}

TEST(AmbientOcclusion, WallShadowsADirectionalLight) {
  const AoFixtureMesh scene(testing::make_floor_and_wall(10.0, 32));
  const std::size_t foot = testing::nearest_vertex(scene.mesh, Vec3f{-2.0f, 0.0f, 0.0f});
  AoOptions o = ao_options(256);
  o.lighting = directional_light(Vec3f{1.0f, 0.0f, 1.0f}, 15.0);  // from behind the wall
  EXPECT_EQ(scene.ao_at(foot, o), 0.0f);
  o.lighting = directional_light(Vec3f{-1.0f, 0.0f, 1.0f}, 15.0);  // from the open side
  EXPECT_NEAR(scene.ao_at(foot, o), std::sqrt(0.5), 2e-3);
}

TEST(AmbientOcclusion, ListedRaysReproduceTheEstimate) {
  // The rays the benchmark traces by itself are the ones the engine casts.
  const AoFixtureMesh bumpy(testing::make_bumpy_sphere(1.0, 3, 0.15, 12.0));
  AoOptions top = ao_options(100, 4);
  top.lighting.model = Lighting::Model::top;
  AoOptions cone = ao_options(48, 5);
  cone.lighting = directional_light(Vec3f{0.3f, -0.2f, 1.0f}, 40.0);
  AoOptions mixed = ao_options(80, 6);
  mixed.lighting.model = Lighting::Model::mixed;
  mixed.lighting.top_share = 0.7;
  AoOptions short_rays = ao_options(64, 3);
  short_rays.max_distance = 0.05;
  for (const AoOptions& o : {ao_options(64, 3), ao_options(64, 3, SampleSequence::random), top,
                             cone, mixed, short_rays}) {
    const auto ao = bumpy.ao(o);
    for (std::size_t v = 0; v < bumpy.mesh.vertex_count(); v += 7) {
      const auto rays =
          ambient_occlusion_rays(bumpy.scene, bumpy.mesh.positions[v], bumpy.normals[v], v, o);
      ASSERT_LE(rays.size(), static_cast<std::size_t>(o.rays));
      float lit = 0.0f;
      for (const AoRay& r : rays) {
        EXPECT_GT(r.weight, 0.0f);
        EXPECT_EQ(r.tfar, static_cast<float>(o.max_distance));
        if (!bumpy.scene.occluded(r.origin, r.direction, r.tnear, r.tfar)) lit += r.weight;
      }
      EXPECT_NEAR(std::min(lit, 1.0f), ao[v], 1e-5f) << "vertex " << v;
    }
  }
}

TEST(AmbientOcclusion, StreamsAndPacketsAgree) {
  // The same rays through two Embree entry points; traversal kernels may differ on a ray that
  // grazes an edge, so allow a ray's worth of difference and demand agreement on average.
  const AoFixtureMesh bumpy(testing::make_bumpy_sphere(1.0, 4, 0.12, 14.0));
  AoOptions o = ao_options(128, 2);
  AoOptions packets = o;
  packets.tracing = AoOptions::Tracing::packets;
  const auto a = bumpy.ao(o), b = bumpy.ao(packets);
  double sum = 0;
  for (std::size_t v = 0; v < a.size(); ++v) {
    ASSERT_NEAR(a[v], b[v], 1.01 / o.rays) << v;
    sum += a[v] - b[v];
  }
  EXPECT_LT(std::abs(sum) / a.size(), 1e-4);
}

TEST(AmbientOcclusion, IsolatedVertexIsLitAndBadInputsThrow) {
  const AoFixtureMesh plane(testing::make_plane(10.0, 4));
  const std::vector<Vec3f> points{Vec3f{0.0f, 0.0f, -1.0f}};
  const std::vector<Vec3f> zero{Vec3f{}};
  EXPECT_EQ(ambient_occlusion(plane.scene, points, zero, ao_options(16))[0], 1.0f);
  EXPECT_THROW(ambient_occlusion(plane.scene, plane.mesh.positions, zero, ao_options(16)), Error);
  EXPECT_THROW(plane.ao(ao_options(0)), Error);
  AoOptions dark = ao_options(16);
  dark.lighting = directional_light(Vec3f{}, 10.0);
  EXPECT_THROW(plane.ao(dark), Error);
  EXPECT_TRUE(ambient_occlusion(plane.scene, {}, {}, ao_options(16)).empty());
}

}  // namespace
}  // namespace countershade
