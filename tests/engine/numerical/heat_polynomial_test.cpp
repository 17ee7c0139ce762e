#include "engine/numerical/heat_polynomial.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "engine/geometry/vertex_adjacency.h"
#include "engine/numerical/scattering.h"
#include "support/test_meshes.h"

namespace countershade {
namespace {

TEST(ChebyshevSeries, StaysWithinTheToleranceOfTheDampingAndIsExactAtZero) {
  const double lambda_max = 400.0;
  for (const double radius : {0.3, 0.5, 1.0}) {
    const auto f = [&](double lambda) { return HeatDiffusion::damping_factor(lambda, radius); };
    const std::vector<double> c = chebyshev_series(f, lambda_max, 1e-9, 1000);
    ASSERT_FALSE(c.empty());
    EXPECT_NEAR(chebyshev_value(c, 0.0, lambda_max), 1.0, 1e-15);
    for (int i = 0; i <= 1000; ++i) {
      const double lambda = lambda_max * i / 1000.0;
      EXPECT_NEAR(chebyshev_value(c, lambda, lambda_max), f(lambda), 2e-9) << lambda;
    }
  }
}

TEST(ChebyshevSeries, IsEmptyWhenTheDegreeCapIsTooLow) {
  const auto f = [](double lambda) { return HeatDiffusion::damping_factor(lambda, 1.0); };
  EXPECT_TRUE(chebyshev_series(f, 1e6, 1e-9, 50).empty());
  // A constant needs degree 0.
  EXPECT_EQ(chebyshev_series([](double) { return 0.25; }, 10.0, 1e-9, 50).size(), 1u);
}

// The first spherical harmonic z / R has M^-1 L z = (2 / R^2) z on an icosphere (to about
// 1e-7), so the bound must be at least 2 / R^2; and it is at most twice the largest
// 2 L_ii / M_i by construction, which on a near-uniform icosphere is a few times the
// typical 12 / h^2.
TEST(HeatSpectrumBound, HoldsTheFirstHarmonicAndIsTwiceTheLargestRowRatio) {
  const double R = 10.0;
  const TriangleMesh sphere = testing::make_icosphere(R, 4);
  const CotanLaplacian l = build_cotan_laplacian(
      sphere, build_vertex_adjacency(sphere.vertex_count(), sphere.triangles));
  const double bound = heat_spectrum_bound(l, l.areas);
  EXPECT_GT(bound, 2.0 / (R * R));
  double largest = 0;
  for (std::size_t i = 0; i < l.size(); ++i)
    largest = std::max(largest, l.diagonal[i] / l.areas[i]);
  EXPECT_DOUBLE_EQ(bound, 2 * largest);
}

/// A bumpy field in [0, 1] with detail at several scales on a real-ish surface.
std::vector<float> bumpy_field(const TriangleMesh& m) {
  std::vector<float> f(m.vertex_count());
  for (std::size_t v = 0; v < f.size(); ++v) {
    const Vec3f& p = m.positions[v];
    const double s = std::sin(1.3 * p.x) * std::cos(0.9 * p.y) + 0.5 * std::sin(4.1 * p.z + p.x);
    const double noise = (v * 2654435761u % 1000) / 999.0;
    f[v] = static_cast<float>(0.5 + 0.25 * s + 0.2 * (noise - 0.5));
  }
  return f;
}

// The polynomial against the conjugate gradients on a bumpy sphere of print size, with fine
// noise and smooth detail: both give the scheme's answer, the polynomial within 1e-9 of the
// damping on the whole spectrum, the conjugate gradients within their 1e-6 residual.
TEST(HeatPolynomial, AgreesWithConjugateGradientsOnABumpySphere) {
  const TriangleMesh m = testing::make_bumpy_sphere(20.0, 5, 0.8, 11.0);
  const HeatDiffusion polynomial(m, HeatSolver::automatic);
  const HeatDiffusion cg(m, HeatSolver::conjugate_gradient);
  const std::vector<float> f = bumpy_field(m);
  for (const double radius : {0.5, 1.0, 2.0}) {
    const BlurTerm term{.radius_mm = radius, .weight = 1.0};
    ASSERT_GT(polynomial.polynomial_degree(std::span(&term, 1)), 0) << radius;
    EXPECT_EQ(cg.polynomial_degree(std::span(&term, 1)), 0);
    const std::vector<float> a = polynomial.blur(f, radius);
    const std::vector<float> b = cg.blur(f, radius);
    double worst = 0;
    for (std::size_t v = 0; v < a.size(); ++v)
      worst = std::max(worst, double(std::abs(a[v] - b[v])));
    EXPECT_LT(worst, 1e-4) << radius;
  }
}

// A sum of two blurs costs conjugate gradients two solves and the polynomial one series, so its
// degree may go twice as high before the default falls back: the first radius (in steps of
// 1.25) whose one-term series is over the cap still gets a polynomial as a two-term sum, and
// it gives the conjugate gradients' answer.
TEST(HeatPolynomial, ASumOfTwoBlursGetsTwiceTheDegreeCap) {
  const TriangleMesh m = testing::make_bumpy_sphere(20.0, 5, 0.8, 11.0);
  const HeatDiffusion polynomial(m, HeatSolver::automatic);
  double radius = 0.5;
  while (radius < 100) {
    const BlurTerm one{.radius_mm = radius, .weight = 1.0};
    if (polynomial.polynomial_degree(std::span(&one, 1)) == 0) break;
    radius *= 1.25;
  }
  ASSERT_LT(radius, 100) << "no radius is over the one-term cap on this mesh";
  const BlurTerm two[] = {{.radius_mm = radius, .weight = 0.7},
                          {.radius_mm = radius / 1.25, .weight = 0.3}};
  const int degree = polynomial.polynomial_degree(two);
  EXPECT_GT(degree, 120) << "radius " << radius;
  const HeatDiffusion cg(m, HeatSolver::conjugate_gradient);
  const std::vector<float> f = bumpy_field(m);
  const std::span<const float> fields[] = {f};
  const std::vector<float> a = polynomial.blur_fields(fields, two).front();
  const std::vector<float> b = cg.blur_fields(fields, two).front();
  double worst = 0;
  for (std::size_t v = 0; v < a.size(); ++v) worst = std::max(worst, double(std::abs(a[v] - b[v])));
  EXPECT_LT(worst, 1e-4) << "radius " << radius << ", degree " << degree;
}

// Where slivers make the spectrum too wide for the cap, the default falls back to conjugate
// gradients and gives their answer exactly.
TEST(HeatPolynomial, FallsBackToConjugateGradientsOnSlivers) {
  TriangleMesh m = testing::make_plane(4.0, 20);
  // Squash one column of vertices almost onto its neighbour: needles with tiny areas.
  for (Vec3f& p : m.positions)
    if (std::abs(p.x - 0.2f) < 1e-3f) p.x = 0.0f + 1e-5f;
  const HeatDiffusion automatic(m), cg(m, HeatSolver::conjugate_gradient);
  const BlurTerm term{.radius_mm = 1.0, .weight = 1.0};
  EXPECT_EQ(automatic.polynomial_degree(std::span(&term, 1)), 0);
  const std::vector<float> f = bumpy_field(m);
  EXPECT_EQ(automatic.blur(f, 1.0), cg.blur(f, 1.0));
}

}  // namespace
}  // namespace countershade
