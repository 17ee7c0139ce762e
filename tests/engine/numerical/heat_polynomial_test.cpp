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
// 1e-7), so the bound must be at least 2 / R^2; and it is at most the row bound, twice the
// largest L_ii / M_i, which on a near-uniform icosphere is a few times the typical 12 / h^2.
TEST(HeatSpectrumBound, HoldsTheFirstHarmonicAndIsAtMostTwiceTheLargestRowRatio) {
  const double R = 10.0;
  const TriangleMesh sphere = testing::make_icosphere(R, 4);
  const CotanLaplacian l = build_cotan_laplacian(
      sphere, build_vertex_adjacency(sphere.vertex_count(), sphere.triangles));
  const double bound = heat_spectrum_bound(l, l.areas);
  EXPECT_GT(bound, 2.0 / (R * R));
  double largest = 0;
  for (std::size_t i = 0; i < l.size(); ++i)
    largest = std::max(largest, l.diagonal[i] / l.areas[i]);
  EXPECT_LE(bound, 2 * largest);
}

/// The largest eigenvalue of L u = lambda M u, by cyclic Jacobi rotations on the dense
/// symmetric S = M^-1/2 L M^-1/2 (a few dozen vertices), checked by its eigenvector's residual.
double dense_largest_eigenvalue(const CotanLaplacian& l, std::span<const double> mass) {
  const std::size_t n = l.size();
  std::vector<double> a(n * n, 0.0), v(n * n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    a[i * n + i] = l.diagonal[i] / mass[i];
    v[i * n + i] = 1.0;
    for (std::uint32_t e = l.pattern.offsets[i]; e < l.pattern.offsets[i + 1]; ++e)
      a[i * n + l.pattern.neighbors[e]] =
          -l.weights[e] / std::sqrt(mass[i] * mass[l.pattern.neighbors[e]]);
  }
  const std::vector<double> s = a;
  for (int sweep = 0; sweep < 100; ++sweep) {
    double off = 0.0, total = 0.0;
    for (std::size_t i = 0; i < n * n; ++i) total += a[i] * a[i];
    for (std::size_t p = 0; p < n; ++p)
      for (std::size_t q = p + 1; q < n; ++q) off += 2 * a[p * n + q] * a[p * n + q];
    if (off <= 1e-30 * total) break;
    for (std::size_t p = 0; p < n; ++p)
      for (std::size_t q = p + 1; q < n; ++q) {
        const double apq = a[p * n + q];
        if (apq == 0.0) continue;
        // The rotation that zeroes a_pq (Golub and Van Loan, Algorithm 8.5.1).
        const double tau = (a[q * n + q] - a[p * n + p]) / (2 * apq);
        const double t = (tau >= 0 ? 1.0 : -1.0) / (std::abs(tau) + std::sqrt(1 + tau * tau));
        const double c = 1 / std::sqrt(1 + t * t), sn = t * c;
        for (std::size_t k = 0; k < n; ++k) {  // columns p, q of A and V
          const double akp = a[k * n + p], akq = a[k * n + q];
          a[k * n + p] = c * akp - sn * akq;
          a[k * n + q] = sn * akp + c * akq;
          const double vkp = v[k * n + p], vkq = v[k * n + q];
          v[k * n + p] = c * vkp - sn * vkq;
          v[k * n + q] = sn * vkp + c * vkq;
        }
        for (std::size_t k = 0; k < n; ++k) {  // rows p, q of A
          const double apk = a[p * n + k], aqk = a[q * n + k];
          a[p * n + k] = c * apk - sn * aqk;
          a[q * n + k] = sn * apk + c * aqk;
        }
      }
  }
  std::size_t top = 0;
  for (std::size_t i = 1; i < n; ++i)
    if (a[i * n + i] > a[top * n + top]) top = i;
  const double lambda = a[top * n + top];
  double residual = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    double sv = 0.0;
    for (std::size_t k = 0; k < n; ++k) sv += s[i * n + k] * v[k * n + top];
    residual = std::max(residual, std::abs(sv - lambda * v[i * n + top]));
  }
  EXPECT_LT(residual, 1e-9 * lambda) << "Jacobi did not converge";
  return lambda;
}

double row_bound(const CotanLaplacian& l, std::span<const double> mass) {
  double bound = 0;
  for (std::size_t i = 0; i < l.size(); ++i) bound = std::max(bound, 2 * l.diagonal[i] / mass[i]);
  return bound;
}

CotanLaplacian laplacian_of(const TriangleMesh& m) {
  return build_cotan_laplacian(m, build_vertex_adjacency(m.vertex_count(), m.triangles));
}

/// Grid vertex (i, j) of make_plane(side, n).
std::uint32_t grid_vertex(int n, int i, int j) {
  return static_cast<std::uint32_t>(j * (n + 1) + i);
}

/// make_plane with the grid vertex (c, c) at the centre moved 99 % of the way to the midpoint
/// of its link edge from (c + 1, c) to (c + 1, c + 1): the triangle between them becomes a
/// sliver with angles of about 2.3, 2.3 and 175 degrees, and the mesh stays unfolded (the
/// one-ring is convex).
TriangleMesh plane_with_sliver(double side_mm, int n) {
  TriangleMesh m = testing::make_plane(side_mm, n);
  const int c = n / 2;
  Vec3f& v = m.positions[grid_vertex(n, c, c)];
  const Vec3f a = m.positions[grid_vertex(n, c + 1, c)],
              b = m.positions[grid_vertex(n, c + 1, c + 1)];
  v.x += 0.99f * ((a.x + b.x) / 2 - v.x);
  v.y += 0.99f * ((a.y + b.y) / 2 - v.y);
  return m;
}

/// make_plane with the one-ring of the centre vertex shrunk to `shrink` around it (the cotangent
/// weights keep): the centre's area falls and its stiffness L_ii / M_i rises 1 / shrink^2
/// times, while its neighbours keep most of their area in the stretched triangles outside.
TriangleMesh plane_with_tiny_vertex(double side_mm, int n, float shrink = 0.05f) {
  TriangleMesh m = testing::make_plane(side_mm, n);
  const int c = n / 2;
  const Vec3f centre = m.positions[grid_vertex(n, c, c)];
  for (const auto& [di, dj] : {std::pair{1, 0}, {1, 1}, {0, 1}, {-1, 0}, {-1, -1}, {0, -1}}) {
    Vec3f& p = m.positions[grid_vertex(n, c + di, c + dj)];
    p.x = centre.x + shrink * (p.x - centre.x);
    p.y = centre.y + shrink * (p.y - centre.y);
  }
  return m;
}

// On small meshes, regular and not, the bound holds the largest generalised eigenvalue (from a
// dense solve) and is at most the row bound 2 max L_ii / M_i it replaces; where a stiff vertex
// is lighter than its neighbours (the sliver's and the tiny one's) it is well below it.
TEST(HeatSpectrumBound, HoldsTheLargestEigenvalueAndIsAtMostTheRowBound) {
  struct Case {
    const char* name;
    TriangleMesh mesh;
    double at_most;  // of the row bound
  };
  const Case cases[] = {{"plane", testing::make_plane(3.0, 6), 1.0},
                        {"icosphere", testing::make_icosphere(5.0, 1), 1.0},
                        {"sliver", plane_with_sliver(3.0, 6), 1.0},
                        {"tiny-area vertex", plane_with_tiny_vertex(3.0, 6), 0.6}};
  for (const Case& c : cases) {
    const CotanLaplacian l = laplacian_of(c.mesh);
    ASSERT_LE(l.size(), 64u);
    const double bound = heat_spectrum_bound(l, l.areas);
    const double lambda = dense_largest_eigenvalue(l, l.areas);
    EXPECT_GE(bound, lambda) << c.name;
    EXPECT_LE(bound, c.at_most * row_bound(l, l.areas)) << c.name;
  }
}

// Neither Gershgorin bound is always the smaller. A star of 8 unit weights around a centre of
// mass 8, the leaves of mass 1: the rows of M^-1 L give 2 max(8 / 8, 1 / 1) = 2, the rows of
// M^-1/2 L M^-1/2 give 1 + 8 / sqrt(8) = 3.83 at the centre; the eigenvalues are 0, 1 (leaves
// against leaves) and 1 + 8 / M_centre = 2 (the centre against all leaves), so the bound is the
// first, and tight.
TEST(HeatSpectrumBound, TakesTheSmallerOfTheTwoGershgorinBounds) {
  TriangleMesh fan;
  fan.positions.push_back({0, 0, 0});
  for (int k = 0; k < 8; ++k)
    fan.positions.push_back({static_cast<float>(std::cos(k * std::numbers::pi / 4)),
                             static_cast<float>(std::sin(k * std::numbers::pi / 4)), 0.0f});
  for (std::uint32_t k = 1; k <= 8; ++k) fan.triangles.push_back({0, k, k % 8 + 1});
  CotanLaplacian l = laplacian_of(fan);
  for (std::size_t i = 0; i < l.size(); ++i) {  // only the spokes, of weight 1
    l.diagonal[i] = 0;
    for (std::uint32_t e = l.pattern.offsets[i]; e < l.pattern.offsets[i + 1]; ++e) {
      l.weights[e] = (i == 0 || l.pattern.neighbors[e] == 0) ? 1.0f : 0.0f;
      l.diagonal[i] += l.weights[e];
    }
  }
  std::vector<double> mass(9, 1.0);
  mass[0] = 8.0;
  EXPECT_DOUBLE_EQ(heat_spectrum_bound(l, mass), 2.0);
  EXPECT_NEAR(dense_largest_eigenvalue(l, mass), 2.0, 1e-12);
  // And the other way: a light centre of mass 1/8 with leaves of mass 1 gives rows 2 * 8 / (1 /
  // 8) = 128 and symmetric 64 + 8 / sqrt(1 / 8) = 86.6; the largest eigenvalue is 64 + 1 = 65.
  mass[0] = 1.0 / 8;
  EXPECT_NEAR(heat_spectrum_bound(l, mass), 64 + 8 * std::sqrt(8.0), 1e-12);
  EXPECT_NEAR(dense_largest_eigenvalue(l, mass), 65.0, 1e-9);
}

/// A bumpy field in [0, 1] with detail at several scales on a real-ish surface.
std::vector<float> bumpy_field(const TriangleMesh& m) {
  std::vector<float> f(m.vertex_count());
  for (std::size_t v = 0; v < f.size(); ++v) {
    const Vec3f& p = m.positions[v];
    const double s = std::sin(1.3 * p.x) * std::cos(0.9 * p.y) + 0.5 * std::sin(4.1 * p.z + p.x);
    const double noise = static_cast<double>(v * 2654435761u % 1000) / 999.0;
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

// Near a sliver and a tiny-area vertex, whose rows set the bound, the polynomial on the
// tightened interval still gives the conjugate gradients' answer: a bound below the spectrum
// would let the series grow without limit on the stiff vertex's mode.
TEST(HeatPolynomial, AgreesWithConjugateGradientsNearASliverAndATinyVertex) {
  for (const auto& [name, m] :
       {std::pair{"sliver", plane_with_sliver(4.0, 16)},
        std::pair{"tiny-area vertex", plane_with_tiny_vertex(4.0, 16, 0.3f)}}) {
    const HeatDiffusion polynomial(m), cg(m, HeatSolver::conjugate_gradient);
    const std::vector<float> f = bumpy_field(m);
    for (const double radius : {0.3, 0.6}) {
      const BlurTerm term{.radius_mm = radius, .weight = 1.0};
      ASSERT_GT(polynomial.polynomial_degree(std::span(&term, 1)), 0) << name << " " << radius;
      const std::vector<float> a = polynomial.blur(f, radius), b = cg.blur(f, radius);
      double worst = 0;
      for (std::size_t v = 0; v < a.size(); ++v)
        worst = std::max(worst, double(std::abs(a[v] - b[v])));
      EXPECT_LT(worst, 1e-4) << name << " " << radius;
    }
  }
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
