#pragma once
// The heat blur as a polynomial of the operator A = M^-1 L (cotangent Laplacian L, lumped
// masses M): a Chebyshev series of the scheme's damping function f(lambda) on an interval
// [0, lambda_max] that holds A's whole spectrum, applied with the three-term recurrence.
//
// Why: the backward Euler scheme of HeatDiffusion applies f(A) = (I + tau A)^-K to a field. A
// polynomial p with |p - f| <= tolerance on the spectrum gives ||p(A) u - f(A) u||_M <=
// tolerance ||u||_M (A is self-adjoint in the M inner product), with one sparse product per
// degree and no inner products, and several fields share each pass over the matrix. The degree
// grows like 12 sqrt(tau lambda_max) for 1e-6, so it wins on meshes without extreme slivers,
// where lambda_max (set by the worst vertex) stays within a few times the typical 4 L_ii / M_i;
// the caller falls back to conjugate gradients above a degree cap.
//
// Exact at lambda = 0 (the series is shifted so that p(0) = f(0)): with f(0) = 1 a constant
// field is kept and the area-weighted mean sum(M u) is kept, since 1' M A = 1' L = 0.

#include <functional>
#include <span>
#include <vector>

#include "engine/numerical/cotan_laplacian.h"

namespace countershade {

/// An upper bound of the spectrum of M^-1 L (masses > 0): the smaller of two Gershgorin bounds
/// of matrices similar to it, the rows of M^-1 L, 2 max_i L_ii / M_i, and the rows of the
/// symmetric M^-1/2 L M^-1/2, max_i (L_ii / M_i + sum_j |L_ij| / sqrt(M_i M_j)). The second is
/// the smaller where a stiff vertex is lighter than its neighbours (slivers, tiny-area
/// vertices): 0.68 times the first on the bunny, whose largest eigenvalue is 0.51 times it. It
/// is not always the smaller: a heavy vertex with many light neighbours of smaller stiffness
/// can raise it above the first, hence the min.
double heat_spectrum_bound(const CotanLaplacian& laplacian, std::span<const double> mass);

/// Coefficients c_0..c_d of sum_k c_k T_k(2 lambda / lambda_max - 1), within tolerance of f on
/// [0, lambda_max] (the sum of the dropped coefficients' magnitudes is at most tolerance) and
/// equal to f at 0. Empty when that needs a degree above max_degree. f must be smooth on the
/// interval (analytic in a neighbourhood of it), as the damping functions are.
std::vector<double> chebyshev_series(const std::function<double(double)>& f, double lambda_max,
                                     double tolerance, int max_degree);

/// The series' value at lambda, sum_k c_k T_k(2 lambda / lambda_max - 1).
double chebyshev_value(std::span<const double> coefficients, double lambda, double lambda_max);

/// p(M^-1 L) field for each field (all of the laplacian's size), p the series on [0,
/// lambda_max]. step() is called once per degree (cancellation and progress; it may throw).
std::vector<std::vector<double>> apply_chebyshev(const CotanLaplacian& laplacian,
                                                 std::span<const double> mass, double lambda_max,
                                                 std::span<const double> coefficients,
                                                 std::span<const std::span<const float>> fields,
                                                 const std::function<void()>& step);

}  // namespace countershade
