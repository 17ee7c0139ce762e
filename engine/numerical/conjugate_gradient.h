#pragma once
// Conjugate gradients for a symmetric positive definite system A x = b, with the Jacobi
// (diagonal) preconditioner P = diag(A)^-1. A is given as a product over rows, so any sparse
// storage serves.
//
// Convergence criterion: the residual r = b - A x, measured in the preconditioner's norm, is
// small relative to the right-hand side,
//   sqrt(r' P r / b' P b) <= tolerance.
// It is checked before the first iteration too, so a start that already solves the system costs
// no product with A. Reductions are summed in fixed blocks in a fixed order: the result does not
// depend on the thread count or on scheduling.

#include <cstddef>
#include <functional>
#include <span>

#include "engine/base/run_control.h"

namespace countershade {

struct ConjugateGradientOptions {
  /// Relative residual in the preconditioner's norm at which the iteration stops (see above).
  double tolerance = 1e-6;
  /// Products with A allowed; still above the tolerance after that many is a failure.
  int max_iterations = 2000;
};

struct ConjugateGradientResult {
  bool converged = false;
  int iterations = 0;              // products with A made
  double relative_residual = 0.0;  // sqrt(r' P r / b' P b) at the end; infinite when b = 0, r != 0
};

/// Writes rows [begin, end) of q = A p. Called concurrently for disjoint row ranges.
using RowProduct = std::function<void(std::size_t begin, std::size_t end, std::span<const double> p,
                                      std::span<double> q)>;

struct SpdSystem {
  RowProduct multiply;                       // A, symmetric positive definite
  std::span<const double> inverse_diagonal;  // 1 / A_ii
  std::span<const double> rhs;               // b
};

/// Improves x in place. On entry residual holds b - A x for the x given (the caller forms it,
/// since it often knows a form without cancellation); on return the residual of the x returned.
/// Calls control.checkpoint() before every iteration (Canceled propagates); failing to converge
/// within options.max_iterations is reported in the result, not thrown.
ConjugateGradientResult conjugate_gradient(const SpdSystem& system, std::span<double> x,
                                           std::span<double> residual,
                                           const ConjugateGradientOptions& options = {},
                                           const RunControl& control = {});

}  // namespace countershade
