#include "engine/numerical/heat_polynomial.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "engine/base/errors.h"
#include "engine/numerical/detail/blocked_loops.h"

namespace countershade {
namespace {

using numerical_detail::blocked_for;

/// The operator of the recurrence, B = (2 / lambda_max) M^-1 L - I, as two per-row factors:
/// (B u)_i = centre_i u_i - scale_i sum_j w_ij u_j.
struct ShiftedOperator {
  const CotanLaplacian& laplacian;
  std::vector<double> centre, scale;
};

ShiftedOperator shifted_operator(const CotanLaplacian& laplacian, std::span<const double> mass,
                                 double lambda_max) {
  const std::size_t n = laplacian.size();
  ShiftedOperator b{laplacian, std::vector<double>(n), std::vector<double>(n)};
  for (std::size_t i = 0; i < n; ++i) {
    b.scale[i] = 2.0 / (lambda_max * mass[i]);
    b.centre[i] = b.scale[i] * laplacian.diagonal[i] - 1.0;
  }
  return b;
}

/// The recurrence for Fields interleaved fields (value f of vertex i at i * Fields + f), so
/// that each pass reads the matrix once for all of them.
template <std::size_t Fields>
void run_recurrence(const ShiftedOperator& b, std::span<const double> c,
                    std::span<const std::span<const float>> fields,
                    std::span<std::vector<double>> out, const std::function<void()>& step) {
  const std::size_t n = b.centre.size();
  const std::uint32_t* offsets = b.laplacian.pattern.offsets.data();
  const std::uint32_t* columns = b.laplacian.pattern.neighbors.data();
  const float* weights = b.laplacian.weights.data();
  // previous = T_{k-1} u, current = T_k u, sum = the partial series.
  std::vector<double> previous(n * Fields), current(n * Fields), sum(n * Fields);
  blocked_for(n, [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i)
      for (std::size_t f = 0; f < Fields; ++f) {
        current[i * Fields + f] = fields[f][i];
        sum[i * Fields + f] = c[0] * fields[f][i];
      }
  });
  // T_1 = B T_0, then T_{k+1} = 2 B T_k - T_{k-1}: the new term overwrites T_{k-1} in place,
  // since row i of it is read only by row i.
  for (std::size_t k = 1; k < c.size(); ++k) {
    step();
    const double twice = k == 1 ? 1.0 : 2.0, keep = k == 1 ? 0.0 : 1.0, ck = c[k];
    blocked_for(n, [&](std::size_t begin, std::size_t end) {
      for (std::size_t i = begin; i < end; ++i) {
        double coupled[Fields] = {};
        for (std::uint32_t e = offsets[i]; e < offsets[i + 1]; ++e) {
          const double w = weights[e];
          const double* x = &current[std::size_t{columns[e]} * Fields];
          for (std::size_t f = 0; f < Fields; ++f) coupled[f] += w * x[f];
        }
        for (std::size_t f = 0; f < Fields; ++f) {
          const std::size_t at = i * Fields + f;
          const double next =
              twice * (b.centre[i] * current[at] - b.scale[i] * coupled[f]) - keep * previous[at];
          previous[at] = next;
          sum[at] += ck * next;
        }
      }
    });
    previous.swap(current);
  }
  // Peak memory: the two terms go before the results are copied out of the sum.
  std::vector<double>().swap(previous);
  std::vector<double>().swap(current);
  for (std::size_t f = 0; f < Fields; ++f) {
    out[f].resize(n);
    for (std::size_t i = 0; i < n; ++i) out[f][i] = sum[i * Fields + f];
  }
}

/// The series of chebyshev_series for one trial degree, empty when it has not converged there.
/// Chebyshev-Gauss interpolation at twice the degree: for the smooth f here the coefficients
/// fall far below the tolerance before the degree, so aliasing is negligible.
std::vector<double> series_at_degree(const std::function<double(double)>& f, double lambda_max,
                                     double tolerance, std::size_t degree) {
  const std::size_t degrees = degree + 1, nodes = 2 * degrees;
  std::vector<double> value(nodes), x(nodes);
  for (std::size_t j = 0; j < nodes; ++j) {
    x[j] = std::cos(std::numbers::pi * (static_cast<double>(j) + 0.5) / static_cast<double>(nodes));
    value[j] = f(lambda_max * (x[j] + 1.0) / 2.0);
  }
  std::vector<double> c(degrees, 0.0), t_previous(nodes, 1.0), t_current(x);
  for (std::size_t j = 0; j < nodes; ++j) c[0] += value[j];
  c[0] /= static_cast<double>(nodes);
  for (std::size_t k = 1; k < degrees; ++k) {
    double s = 0.0;
    for (std::size_t j = 0; j < nodes; ++j) s += value[j] * t_current[j];
    c[k] = 2.0 * s / static_cast<double>(nodes);
    for (std::size_t j = 0; j < nodes; ++j) {
      const double next = 2.0 * x[j] * t_current[j] - t_previous[j];
      t_previous[j] = t_current[j];
      t_current[j] = next;
    }
  }
  // The shortest series whose dropped tail is within the tolerance; the last coefficient
  // computed must itself be negligible, or the series has not converged at this degree.
  double tail = 0.0;
  std::size_t keep = degrees;
  while (keep > 1 && tail + std::abs(c[keep - 1]) <= tolerance) tail += std::abs(c[--keep]);
  if (keep == degrees) return {};
  c.resize(keep);
  // p(0) = f(0) exactly: T_k(-1) = (-1)^k. The shift moves p by at most the tail elsewhere.
  double at_zero = 0.0;
  for (std::size_t k = 0; k < keep; ++k) at_zero += (k % 2 == 0 ? 1.0 : -1.0) * c[k];
  c[0] += f(0.0) - at_zero;
  return c;
}

/// Whether the series is within twice the tolerance of f on a grid much finer than its nodes,
/// and on points approaching 0 geometrically: a trial degree too low to resolve f's fall near
/// 0 (the damping of a wide spectrum) can alias into small coefficients that look converged.
bool within_tolerance(std::span<const double> c, const std::function<double(double)>& f,
                      double lambda_max, double tolerance) {
  auto p = [&](double lambda) { return chebyshev_value(c, lambda, lambda_max); };
  const std::size_t points = 8 * c.size() + 64;
  for (std::size_t j = 0; j <= points; ++j) {
    const double x =
        std::cos(std::numbers::pi * static_cast<double>(j) / static_cast<double>(points));
    const double lambda = lambda_max * (x + 1.0) / 2.0;
    if (std::abs(p(lambda) - f(lambda)) > 2.0 * tolerance) return false;
  }
  for (double lambda = lambda_max / 2; lambda > lambda_max * 1e-12; lambda /= 2)
    if (std::abs(p(lambda) - f(lambda)) > 2.0 * tolerance) return false;
  return true;
}

}  // namespace

double chebyshev_value(std::span<const double> c, double lambda, double lambda_max) {
  const double x = 2.0 * lambda / lambda_max - 1.0;
  double previous = 1.0, current = x, sum = c.empty() ? 0.0 : c[0];
  for (std::size_t k = 1; k < c.size(); ++k) {
    sum += c[k] * current;
    const double next = 2.0 * x * current - previous;
    previous = current;
    current = next;
  }
  return sum;
}

double heat_spectrum_bound(const CotanLaplacian& laplacian, std::span<const double> mass) {
  // Both from the matrices the recurrence applies (the float weights, the double diagonal),
  // so they bound its spectrum, not a rounded neighbour's. Row i of M^-1 L sums to
  // L_ii / M_i + sum_j w_ij / M_i = 2 L_ii / M_i; of M^-1/2 L M^-1/2 to L_ii / M_i + sum_j w_ij /
  // sqrt(M_i M_j). Both matrices have the spectrum of the generalised problem L u = lambda M u.
  const std::uint32_t* offsets = laplacian.pattern.offsets.data();
  const std::uint32_t* columns = laplacian.pattern.neighbors.data();
  const float* weights = laplacian.weights.data();
  double by_rows = 0.0, symmetric = 0.0;
  for (std::size_t i = 0; i < laplacian.size(); ++i) {
    const double stiffness = laplacian.diagonal[i] / mass[i];
    double coupled = 0.0;
    for (std::uint32_t e = offsets[i]; e < offsets[i + 1]; ++e)
      coupled += weights[e] / std::sqrt(mass[columns[e]]);
    by_rows = std::max(by_rows, 2.0 * stiffness);
    symmetric = std::max(symmetric, stiffness + coupled / std::sqrt(mass[i]));
  }
  return std::min(by_rows, symmetric);
}

std::vector<double> chebyshev_series(const std::function<double(double)>& f, double lambda_max,
                                     double tolerance, int max_degree) {
  if (!(lambda_max > 0) || max_degree < 1) return {f(0.0)};
  // Doubling degrees: the work, about 20 d^2, stays far below one pass over a mesh.
  const auto largest = static_cast<std::size_t>(max_degree);
  for (std::size_t degree = std::min<std::size_t>(16, largest);;
       degree = std::min(2 * degree, largest)) {
    std::vector<double> c = series_at_degree(f, lambda_max, tolerance, degree);
    if (!c.empty() && within_tolerance(c, f, lambda_max, tolerance)) return c;
    if (degree == largest) return {};
  }
}

std::vector<std::vector<double>> apply_chebyshev(const CotanLaplacian& laplacian,
                                                 std::span<const double> mass, double lambda_max,
                                                 std::span<const double> coefficients,
                                                 std::span<const std::span<const float>> fields,
                                                 const std::function<void()>& step) {
  const std::size_t n = laplacian.size();
  if (coefficients.empty()) throw Error("apply_chebyshev: no coefficients");
  if (mass.size() != n) throw Error("apply_chebyshev: mass and laplacian differ in size");
  for (const auto& field : fields)
    if (field.size() != n)
      throw Error("apply_chebyshev: a field has " + std::to_string(field.size()) + " values for " +
                  std::to_string(n) + " vertices");
  std::vector<std::vector<double>> out(fields.size());
  if (n == 0) return out;
  const ShiftedOperator b = shifted_operator(laplacian, mass, lambda_max);
  // Groups of up to three fields: one pass over the matrix each, and their values of a vertex
  // still share a cache line.
  for (std::size_t first = 0; first < fields.size(); first += 3) {
    const std::size_t count = std::min<std::size_t>(3, fields.size() - first);
    const auto group = fields.subspan(first, count);
    const auto group_out = std::span(out).subspan(first, count);
    if (count == 1) run_recurrence<1>(b, coefficients, group, group_out, step);
    if (count == 2) run_recurrence<2>(b, coefficients, group, group_out, step);
    if (count == 3) run_recurrence<3>(b, coefficients, group, group_out, step);
  }
  return out;
}

}  // namespace countershade
