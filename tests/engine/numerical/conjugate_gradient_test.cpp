// The solver on systems whose answers are known: a diagonal system (one step with the Jacobi
// preconditioner), a tridiagonal one (converges to the chosen solution within the stated
// tolerance), a start that is already the solution (no work), and an iteration cap too small
// to converge (reported, not thrown).
#include "engine/numerical/conjugate_gradient.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stop_token>
#include <vector>

#include "engine/base/errors.h"

namespace countershade {
namespace {

// A = tridiag(-1, 2 + shift, -1) of size n: the 1D Laplacian made positive definite.
struct Tridiagonal {
  std::size_t n;
  double shift;

  double diagonal() const { return 2.0 + shift; }
  void multiply(std::size_t begin, std::size_t end, std::span<const double> p,
                std::span<double> q) const {
    for (std::size_t i = begin; i < end; ++i) {
      q[i] = diagonal() * p[i];
      if (i > 0) q[i] -= p[i - 1];
      if (i + 1 < n) q[i] -= p[i + 1];
    }
  }
  std::vector<double> times(const std::vector<double>& x) const {
    std::vector<double> y(n);
    multiply(0, n, x, y);
    return y;
  }
};

// The residual b - A x the caller hands in, formed directly.
std::vector<double> residual_of(const Tridiagonal& a, const std::vector<double>& b,
                                const std::vector<double>& x) {
  std::vector<double> r = a.times(x);
  for (std::size_t i = 0; i < r.size(); ++i) r[i] = b[i] - r[i];
  return r;
}

struct TridiagonalProblem {
  Tridiagonal a;
  std::vector<double> solution, b, inverse_diagonal;

  explicit TridiagonalProblem(std::size_t n, double shift = 0.01) : a{n, shift} {
    for (std::size_t i = 0; i < n; ++i)
      solution.push_back(std::sin(0.3 * static_cast<double>(i)) + 0.1 * static_cast<double>(i));
    b = a.times(solution);
    inverse_diagonal.assign(n, 1.0 / a.diagonal());
  }
  SpdSystem system() const {
    return {.multiply = [this](std::size_t begin, std::size_t end, std::span<const double> p,
                               std::span<double> q) { a.multiply(begin, end, p, q); },
            .inverse_diagonal = inverse_diagonal,
            .rhs = b};
  }
};

TEST(ConjugateGradient, SolvesADiagonalSystemInOneStep) {
  const std::vector<double> d{1.0, 4.0, 0.5, 10.0}, b{2.0, -8.0, 1.0, 5.0};
  std::vector<double> inverse(d.size());
  for (std::size_t i = 0; i < d.size(); ++i) inverse[i] = 1.0 / d[i];
  const SpdSystem system{
      .multiply =
          [&](std::size_t begin, std::size_t end, std::span<const double> p, std::span<double> q) {
            for (std::size_t i = begin; i < end; ++i) q[i] = d[i] * p[i];
          },
      .inverse_diagonal = inverse,
      .rhs = b};
  std::vector<double> x(d.size(), 0.0), r = b;  // x = 0, so r = b
  const ConjugateGradientResult result = conjugate_gradient(system, x, r);
  EXPECT_TRUE(result.converged);
  EXPECT_EQ(result.iterations, 1);
  for (std::size_t i = 0; i < d.size(); ++i) {
    EXPECT_DOUBLE_EQ(x[i], b[i] / d[i]);
    EXPECT_NEAR(r[i], 0.0, 1e-15);
  }
  EXPECT_LE(result.relative_residual, 1e-15);
}

TEST(ConjugateGradient, SolvesATridiagonalSystemToTheStatedTolerance) {
  const TridiagonalProblem problem(200);
  for (const double tolerance : {1e-4, 1e-8, 1e-12}) {
    std::vector<double> x(200, 0.0), r = problem.b;
    const auto result =
        conjugate_gradient(problem.system(), x, r, {.tolerance = tolerance, .max_iterations = 400});
    EXPECT_TRUE(result.converged) << tolerance;
    EXPECT_GT(result.iterations, 1);
    EXPECT_LE(result.iterations, 200 + 20);  // n steps in exact arithmetic, a little more in ours
    EXPECT_LE(result.relative_residual, tolerance);
    // The residual handed back is the residual of the x handed back.
    const std::vector<double> direct = residual_of(problem.a, problem.b, x);
    double error = 0, solution_norm = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      EXPECT_NEAR(r[i], direct[i], 1e-9 * std::abs(problem.b[i]) + 1e-12);
      error += (x[i] - problem.solution[i]) * (x[i] - problem.solution[i]);
      solution_norm += problem.solution[i] * problem.solution[i];
    }
    // The condition number of A is below 4 / shift = 400, so the error follows the residual.
    EXPECT_LE(std::sqrt(error / solution_norm), 400 * tolerance) << tolerance;
  }
}

TEST(ConjugateGradient, AStartAtTheSolutionCostsNothing) {
  const TridiagonalProblem problem(50);
  std::vector<double> x = problem.solution, r(50, 0.0);
  const auto result = conjugate_gradient(problem.system(), x, r);
  EXPECT_TRUE(result.converged);
  EXPECT_EQ(result.iterations, 0);
  EXPECT_EQ(x, problem.solution);
  EXPECT_EQ(result.relative_residual, 0.0);
}

TEST(ConjugateGradient, ACapTooSmallIsReportedNotThrown) {
  const TridiagonalProblem problem(200);
  std::vector<double> x(200, 0.0), r = problem.b;
  const auto result =
      conjugate_gradient(problem.system(), x, r, {.tolerance = 1e-10, .max_iterations = 3});
  EXPECT_FALSE(result.converged);
  EXPECT_EQ(result.iterations, 3);
  EXPECT_GT(result.relative_residual, 1e-10);
  EXPECT_LT(result.relative_residual, 1.0);  // it did make progress
}

TEST(ConjugateGradient, ChecksForCancellationAndSizes) {
  const TridiagonalProblem problem(20);
  std::stop_source stop;
  stop.request_stop();
  RunControl canceled;
  canceled.stop = stop.get_token();
  std::vector<double> x(20, 0.0), r = problem.b;
  EXPECT_THROW(conjugate_gradient(problem.system(), x, r, {}, canceled), Canceled);
  std::vector<double> short_r(19);
  EXPECT_THROW(conjugate_gradient(problem.system(), x, short_r), Error);
}

}  // namespace
}  // namespace countershade
