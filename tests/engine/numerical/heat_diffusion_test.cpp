#include <algorithm>
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "engine/base/errors.h"
#include "engine/geometry/prepare.h"
#include "engine/geometry/print_size.h"
#include "engine/numerical/scattering.h"
#include "support/geometry_meshes.h"
#include "support/test_meshes.h"

namespace countershade {
namespace {

double weighted_sum(std::span<const double> areas, std::span<const float> u) {
  double s = 0;
  for (std::size_t i = 0; i < u.size(); ++i) s += areas[i] * u[i];
  return s;
}

std::vector<float> wavy_field(const TriangleMesh& m, double k) {
  std::vector<float> f(m.vertex_count());
  for (std::size_t v = 0; v < f.size(); ++v) {
    const Vec3f& p = m.positions[v];
    f[v] = static_cast<float>(0.5 + 0.5 * std::sin(k * p.x) * std::cos(k * p.y + 0.3 * p.z));
  }
  return f;
}

TEST(HeatDiffusion, ConstantFieldIsAFixedPoint) {
  const TriangleMesh meshes[] = {testing::make_bumpy_sphere(5.0, 4, 0.2, 9.0),
                                 testing::make_plane(4.0, 16)};
  for (const TriangleMesh& m : meshes) {
    const HeatDiffusion heat(m);
    const std::vector<float> f(m.vertex_count(), 0.375f);
    for (const double radius : {0.2, 1.0, 5.0})
      for (const float v : heat.blur(f, radius)) EXPECT_NEAR(v, 0.375f, 1e-6f);
  }
}

TEST(HeatDiffusion, KeepsTheAreaWeightedMean) {
  const TriangleMesh meshes[] = {testing::make_bumpy_sphere(5.0, 4, 0.2, 9.0),
                                 testing::make_plane(4.0, 16)};
  for (const TriangleMesh& m : meshes) {
    const HeatDiffusion heat(m);
    const std::vector<float> f = wavy_field(m, 2.0);
    const double before = weighted_sum(heat.vertex_areas(), f);
    for (const double radius : {0.3, 1.5}) {
      const std::vector<float> u = heat.blur(f, radius);
      // Float storage of the result limits this to about 1e-7 per value.
      EXPECT_NEAR(weighted_sum(heat.vertex_areas(), u), before, 1e-6 * std::abs(before));
    }
  }
}

TEST(HeatDiffusion, VertexAreasSumToTheSurfaceArea) {
  const HeatDiffusion heat(testing::make_plane(3.0, 10));
  double total = 0;
  for (const double a : heat.vertex_areas()) total += a;
  EXPECT_NEAR(total, 9.0, 1e-9);
}

// The l = 1 harmonic f = z on a sphere of radius R is an eigenfunction of the Laplace-Beltrami
// operator with lambda = 2 / R^2. With K backward Euler substeps over t = radius^2 / 2 the
// scheme damps it by (1 + t lambda / K)^-K, not by the exact exp(-t lambda): at t lambda = 1,
// 0.390 against 0.368. On an icosphere z stays an eigenvector of the lumped cotangent
// operator with an eigenvalue within about 1e-7 of 2 / R^2 (measured: amplitude within 3e-7
// of the scheme's factor), so 1e-4 is a tight tolerance that still separates the two
// answers (6 % apart) by a factor of 600.
TEST(HeatDiffusion, DampsTheFirstSphericalHarmonicByTheSchemesFactor) {
  const double R = 10.0;
  const TriangleMesh sphere = testing::make_icosphere(R, 5);
  const HeatDiffusion heat(sphere);
  std::vector<float> f(sphere.vertex_count());
  for (std::size_t v = 0; v < f.size(); ++v) f[v] = sphere.positions[v].z / static_cast<float>(R);
  const double lambda = 2.0 / (R * R);
  for (const double radius : {1.0, R}) {
    const std::vector<float> u = heat.blur(f, radius);
    // Least-squares amplitude of z in the result, area weighted.
    double uz = 0, zz = 0, residual = 0;
    const auto areas = heat.vertex_areas();
    for (std::size_t v = 0; v < f.size(); ++v) {
      uz += areas[v] * u[v] * f[v];
      zz += areas[v] * f[v] * f[v];
    }
    const double amplitude = uz / zz;
    for (std::size_t v = 0; v < f.size(); ++v)
      residual = std::max(residual, std::abs(u[v] - amplitude * f[v]));
    const double expected = HeatDiffusion::damping_factor(lambda, radius);
    EXPECT_NEAR(amplitude, expected, 1e-4 * expected) << "radius " << radius;
    EXPECT_LT(residual, 1e-3) << "the field stays a multiple of z";
  }
  const double t = R * R / 2;
  EXPECT_NEAR(HeatDiffusion::damping_factor(lambda, R),
              std::pow(1 + t * lambda / HeatDiffusion::kSubsteps, -HeatDiffusion::kSubsteps),
              1e-15);
  EXPECT_GT(HeatDiffusion::damping_factor(lambda, R) - std::exp(-t * lambda), 0.015);
}

// In the plane, heat flow for t = sigma^2 / 2 is the Gaussian blur of standard deviation
// sigma: a wave cos(k x) is damped by exp(-sigma^2 k^2 / 2), and the scheme by
// (1 + sigma^2 k^2 / 2K)^-K. The wave meets the plate's edges with zero slope, so the free
// (Neumann) boundary leaves it an eigenfunction. Grid spacing 0.125 mm puts the discrete
// eigenvalue within 1 % of k^2: 1.5 % tolerance on the factor.
TEST(HeatDiffusion, MatchesTheGaussianOfSigmaRadiusInThePlane) {
  const double side = 10.0, wavelength = 2.5, sigma = 0.5;
  const TriangleMesh plane = testing::make_plane(side, 80);
  const double k = 2 * std::numbers::pi / wavelength;
  std::vector<float> f(plane.vertex_count());
  for (std::size_t v = 0; v < f.size(); ++v)
    f[v] = static_cast<float>(std::cos(k * plane.positions[v].x));
  const std::vector<float> u = HeatDiffusion(plane).blur(f, sigma);
  double uf = 0, ff = 0;
  for (std::size_t v = 0; v < f.size(); ++v) uf += u[v] * f[v], ff += f[v] * f[v];
  const double amplitude = uf / ff;
  const double scheme = HeatDiffusion::damping_factor(k * k, sigma);
  const double gaussian = std::exp(-sigma * sigma * k * k / 2);
  EXPECT_NEAR(amplitude, scheme, 0.015 * scheme);
  EXPECT_NEAR(amplitude, gaussian, 0.05 * gaussian);
}

// One shape at two resolutions: the level-4 icosphere's vertices are the first ones of the
// level-5 sphere, at the same places. Radius 1 mm on a 10 mm sphere (edges 0.66 and 0.33 mm).
// The heat blur agrees there to within 0.02 on a field of range 1 (measured 0.009, while the
// blur itself changes the field by up to 0.29); eq. 1 with a fixed iteration count blurs the
// dense mesh far less and misses by 0.23.
TEST(HeatDiffusion, SameShapeAtTwoResolutionsGivesTheSameField) {
  const TriangleMesh coarse = testing::make_icosphere(10.0, 4);
  const TriangleMesh fine = testing::make_icosphere(10.0, 5);
  const std::vector<float> fc = wavy_field(coarse, 1.0), ff = wavy_field(fine, 1.0);
  const std::vector<float> uc = HeatDiffusion(coarse).blur(fc, 1.0);
  const std::vector<float> uf = HeatDiffusion(fine).blur(ff, 1.0);
  double worst = 0, change = 0;
  for (std::size_t v = 0; v < coarse.vertex_count(); ++v) {
    ASSERT_EQ(coarse.positions[v], fine.positions[v]);
    worst = std::max(worst, double(std::abs(uc[v] - uf[v])));
    change = std::max(change, double(std::abs(uc[v] - fc[v])));
  }
  EXPECT_LT(worst, 0.02);
  EXPECT_GT(change, 0.1)
      << "the blur must actually do something for the comparison to mean anything";

  const auto lc =
      laplacian_diffusion(build_vertex_adjacency(coarse.vertex_count(), coarse.triangles), fc, 10);
  const auto lf =
      laplacian_diffusion(build_vertex_adjacency(fine.vertex_count(), fine.triangles), ff, 10);
  double laplacian_worst = 0;
  for (std::size_t v = 0; v < coarse.vertex_count(); ++v)
    laplacian_worst = std::max(laplacian_worst, double(std::abs(lc[v] - lf[v])));
  EXPECT_GT(laplacian_worst, 0.1);
}

TEST(HeatDiffusion, StaysWithinTheInputRangeAndIsIndependentOfThreads) {
  const TriangleMesh m = testing::make_bumpy_sphere(5.0, 4, 0.4, 12.0);
  std::vector<float> f(m.vertex_count());
  for (std::size_t v = 0; v < f.size(); ++v) f[v] = (v * 2654435761u % 1000) / 999.0f;  // noise
  const HeatDiffusion heat(m);
  RunControl one;
  one.threads = 1;
  const std::vector<float> u = heat.blur(f, 0.5, one);
  for (const float x : u) {
    EXPECT_GE(x, -1e-6f);
    EXPECT_LE(x, 1 + 1e-6f);
  }
  RunControl two;
  two.threads = 2;
  EXPECT_EQ(heat.blur(f, 0.5, two), u);
}

TEST(HeatDiffusion, HandlesSliversAndUnusedVertices) {
  // A fan of needles (angles far below 1 degree) plus a vertex no face uses.
  TriangleMesh m;
  m.positions.push_back({0, 0, 0});
  for (int i = 0; i <= 40; ++i) {
    const double a = i * 1e-4;
    m.positions.push_back(Vec3f(Vec3d{std::cos(a), std::sin(a), 0.0}));
  }
  for (std::uint32_t i = 1; i <= 40; ++i) m.triangles.push_back({0, i, i + 1});
  m.positions.push_back({5, 5, 5});
  std::vector<float> f(m.vertex_count(), 0.0f);
  f[0] = 1.0f;
  f.back() = 0.25f;
  const std::vector<float> u = HeatDiffusion(m).blur(f, 0.3);
  for (const float x : u) EXPECT_TRUE(std::isfinite(x));
  EXPECT_FLOAT_EQ(u.back(), 0.25f);  // the unused vertex keeps its value
}

// blur_fields is the weighted sum of single blurs, field by field, for both solvers; a zero
// radius copies its share of the field.
TEST(HeatDiffusion, BlurFieldsIsTheWeightedSumOfSingleBlurs) {
  const TriangleMesh m = testing::make_bumpy_sphere(5.0, 4, 0.3, 9.0);
  for (const HeatSolver solver : {HeatSolver::automatic, HeatSolver::conjugate_gradient}) {
    const HeatDiffusion heat(m, solver);
    const std::vector<float> f = wavy_field(m, 2.0), g = wavy_field(m, 5.0), h = wavy_field(m, 1.0);
    const std::vector<float> fa = heat.blur(f, 0.4), fb = heat.blur(f, 1.2);
    const std::vector<float> ga = heat.blur(g, 0.4), gb = heat.blur(g, 1.2);
    const std::vector<float> ha = heat.blur(h, 0.4), hb = heat.blur(h, 1.2);
    const std::span<const float> fields[] = {f, g, h, f};
    const BlurTerm terms[] = {{0.4, 0.7}, {1.2, 0.2}, {0.0, 0.1}};
    const auto out = heat.blur_fields(fields, terms);
    ASSERT_EQ(out.size(), 4u);
    for (std::size_t v = 0; v < f.size(); ++v) {
      EXPECT_NEAR(out[0][v], 0.7 * fa[v] + 0.2 * fb[v] + 0.1 * f[v], 2e-6);
      EXPECT_NEAR(out[1][v], 0.7 * ga[v] + 0.2 * gb[v] + 0.1 * g[v], 2e-6);
      EXPECT_NEAR(out[2][v], 0.7 * ha[v] + 0.2 * hb[v] + 0.1 * h[v], 2e-6);
    }
    EXPECT_EQ(out[3], out[0]) << "the fourth field is the first again, in a second group";
  }
}

TEST(HeatDiffusion, ZeroRadiusBadInputProgressAndCancellation) {
  const TriangleMesh m = testing::make_plane(2.0, 8);
  const HeatDiffusion heat(m);
  const std::vector<float> f = wavy_field(m, 3.0);
  EXPECT_EQ(heat.blur(f, 0.0), f);
  EXPECT_THROW(heat.blur(f, -1.0), ParamError);
  EXPECT_THROW(heat.blur(std::vector<float>(3), 1.0), Error);

  std::vector<double> fractions;
  RunControl control;
  control.on_progress = [&](Stage s, double x) {
    EXPECT_EQ(s, Stage::scattering);
    fractions.push_back(x);
  };
  heat.blur(f, 0.5, control);
  ASSERT_GE(fractions.size(), 2u);
  EXPECT_TRUE(std::is_sorted(fractions.begin(), fractions.end()));
  EXPECT_DOUBLE_EQ(fractions.back(), 1.0);

  EXPECT_THROW(heat.blur(f, 0.5, testing::cancelled_control()), Canceled);
}

}  // namespace
}  // namespace countershade

namespace countershade {
namespace {

TEST(HeatDiffusion, InvariantsOnTheStanfordBunnyAtPrintSize) {
  const std::optional<TriangleMesh> bunny = testing::load_bunny();
  if (!bunny) GTEST_SKIP() << "../shared/meshes/stanford-bunny.obj not found; scan tests skipped";
  PreparedMesh p = prepare_mesh(*bunny);
  const Placement placement = place_for_print(p.mesh.positions, {});  // 100 mm tall
  for (Vec3f& q : p.mesh.positions) q = placement.apply(q);
  const HeatDiffusion heat(p.mesh, p.adjacency);

  const std::vector<float> constant(p.mesh.vertex_count(), 0.8f);
  for (const float v : heat.blur(constant, 0.5)) EXPECT_NEAR(v, 0.8f, 1e-6f);

  std::vector<float> f(p.mesh.vertex_count());
  for (std::size_t v = 0; v < f.size(); ++v) f[v] = (v * 2654435761u % 1000) / 999.0f;
  const double before = weighted_sum(heat.vertex_areas(), f);
  const std::vector<float> u = heat.blur(f, 0.5);
  EXPECT_NEAR(weighted_sum(heat.vertex_areas(), u), before, 1e-6 * before);
  const auto [lo, hi] = std::minmax_element(u.begin(), u.end());
  EXPECT_GE(*lo, -1e-6f);
  EXPECT_LE(*hi, 1 + 1e-6f);
  EXPECT_LT(*hi - *lo, 0.9f) << "noise at the vertex spacing is mostly removed";
}

}  // namespace
}  // namespace countershade
