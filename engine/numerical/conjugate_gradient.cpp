#include "engine/numerical/conjugate_gradient.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "engine/base/errors.h"
#include "engine/numerical/detail/blocked_loops.h"

namespace countershade {

using numerical_detail::blocked_for;
using numerical_detail::blocked_sum;

ConjugateGradientResult conjugate_gradient(const SpdSystem& system, std::span<double> x,
                                           std::span<double> residual,
                                           const ConjugateGradientOptions& options,
                                           const RunControl& control) {
  const std::size_t n = x.size();
  if (residual.size() != n || system.rhs.size() != n || system.inverse_diagonal.size() != n)
    throw Error("conjugate_gradient: x, residual, rhs and inverse_diagonal differ in size");
  const std::span<const double> inverse_diagonal = system.inverse_diagonal;
  const std::span<const double> b = system.rhs;
  std::span<double> r = residual;
  std::vector<double> p(n), q(n);

  // z = P r is kept only as the first search direction; after that rz = r' P r is enough.
  double rz = blocked_sum(n, [&](std::size_t begin, std::size_t end) {
    double s = 0.0;
    for (std::size_t i = begin; i < end; ++i) {
      p[i] = inverse_diagonal[i] * r[i];
      s += r[i] * p[i];
    }
    return s;
  });
  const double b_norm = blocked_sum(n, [&](std::size_t begin, std::size_t end) {
    double s = 0.0;
    for (std::size_t i = begin; i < end; ++i) s += b[i] * b[i] * inverse_diagonal[i];
    return s;
  });
  const double stop = options.tolerance * options.tolerance * b_norm;

  ConjugateGradientResult result;
  while (rz > stop && result.iterations < options.max_iterations) {
    control.checkpoint();
    ++result.iterations;
    const double pq = blocked_sum(n, [&](std::size_t begin, std::size_t end) {
      system.multiply(begin, end, p, q);
      double s = 0.0;
      for (std::size_t i = begin; i < end; ++i) s += p[i] * q[i];
      return s;
    });
    const double alpha = rz / pq;
    const double rz_next = blocked_sum(n, [&](std::size_t begin, std::size_t end) {
      double s = 0.0;
      for (std::size_t i = begin; i < end; ++i) {
        x[i] += alpha * p[i];
        r[i] -= alpha * q[i];
        s += r[i] * r[i] * inverse_diagonal[i];
      }
      return s;
    });
    const double beta = rz_next / rz;
    rz = rz_next;
    if (rz <= stop) break;
    blocked_for(n, [&](std::size_t begin, std::size_t end) {
      for (std::size_t i = begin; i < end; ++i) p[i] = inverse_diagonal[i] * r[i] + beta * p[i];
    });
  }
  result.converged = !(rz > stop);
  if (b_norm > 0.0) {
    result.relative_residual = std::sqrt(rz / b_norm);
  } else {
    result.relative_residual = rz > 0.0 ? std::numeric_limits<double>::infinity() : 0.0;
  }
  return result;
}

}  // namespace countershade
