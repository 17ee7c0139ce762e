#include "engine/numerical/scattering.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "engine/base/errors.h"
#include "engine/base/thread_budget.h"
#include "engine/numerical/conjugate_gradient.h"
#include "engine/numerical/cotan_laplacian.h"
#include "engine/numerical/detail/blocked_loops.h"
#include "engine/numerical/heat_polynomial.h"

namespace countershade {
namespace {

using numerical_detail::blocked_for;
using numerical_detail::blocked_sum;

void check_field(std::size_t field, std::size_t vertices, const char* what) {
  if (field != vertices)
    throw Error(std::string(what) + ": field has " + std::to_string(field) + " values for " +
                std::to_string(vertices) + " vertices");
}

/// Relative residual, in the Jacobi preconditioner's norm, at which CG stops. The blurred AO
/// is needed to about 1e-4 (an 8-bit grey step after normalisation); with the condition of
/// M + tau L at most about 10 on print-sized meshes this leaves errors near 1e-5.
constexpr ConjugateGradientOptions kCgOptions{.tolerance = 1e-6, .max_iterations = 2000};

/// The polynomial's distance to the scheme's damping on the spectrum, per unit of summed term
/// weight. It bounds the error in the area-weighted norm; a single vertex can see up to about
/// sqrt(vertices) times that (measured on the bunny: 1e-6 left 1.8e-4), so it is set far
/// below the 1e-4 a blurred AO needs. Measured against conjugate gradients run to 1e-11:
/// 6e-8 on the blurred AO, 8e-6 on the glow (bunny, blur_bench).
constexpr double kPolynomialTolerance = 1e-9;
/// Above this degree per blur term conjugate gradients are cheaper: on a 0.8M-vertex mesh one
/// blur by them costs about as much as 120 polynomial terms (tests/benchmarks/blur_bench, 1
/// thread). A sum of blurs is one polynomial but one CG solve per term, so its cap is this
/// times the terms: the glow's two sigmas on a 3.2M-vertex torus need degree 125 or so, and
/// took CG at twice the cost under a cap of 120 (README, Performance).
constexpr int kMaxPolynomialDegreePerTerm = 120;

void check_radius(double radius_mm) {
  if (!std::isfinite(radius_mm) || radius_mm < 0)
    throw ParamError("scattering.radius_mm", "must be a non-negative number of millimetres");
}

}  // namespace

std::vector<float> laplacian_diffusion(const VertexAdjacency& adjacency,
                                       std::span<const float> field, int iterations,
                                       const RunControl& control) {
  check_field(field.size(), adjacency.vertex_count(), "laplacian_diffusion");
  if (iterations < 0) throw ParamError("scattering.iterations", "must not be negative");
  std::vector<float> current(field.begin(), field.end()), next(field.size());
  StageProgress progress(control, Stage::scattering, static_cast<std::size_t>(iterations));
  with_thread_budget(control.threads, [&] {
    for (int it = 0; it < iterations; ++it) {
      // Jacobi: every vertex reads only the previous iterate (eq. 1 applied to all at once).
      blocked_for(field.size(), [&](std::size_t begin, std::size_t end) {
        for (std::size_t v = begin; v < end; ++v) {
          const auto neighbours = adjacency.neighbors_of(static_cast<std::uint32_t>(v));
          if (neighbours.empty()) {
            next[v] = current[v];
            continue;
          }
          double sum = 0.0;
          for (const std::uint32_t w : neighbours) sum += current[w];
          next[v] = static_cast<float>(sum / static_cast<double>(neighbours.size()));
        }
      });
      current.swap(next);
      progress.advance(1);
    }
    return 0;
  });
  progress.finish();
  return current;
}

struct HeatDiffusion::Impl {
  CotanLaplacian laplacian;
  /// Vertex areas used as the mass matrix; a vertex without area (isolated or only on
  /// zero-area faces) gets mass 1 and no coupling, so it keeps its value.
  std::vector<double> mass;
  HeatSolver solver = HeatSolver::automatic;
  double lambda_max = 0.0;  // bounds the spectrum of M^-1 L
  /// The solver stores vertices in breadth-first order: row r holds vertex vertex_of[r], and
  /// vertex v sits in row row_of[v]. The laplacian and mass above are in row order.
  std::vector<std::uint32_t> vertex_of, row_of;
  std::vector<double> areas;  // lumped vertex areas in the mesh's own order

  /// The polynomial for the terms, empty where conjugate gradients serve.
  std::vector<double> series(std::span<const BlurTerm> terms) const;
  std::vector<double> cg_blur(std::span<const float> field, double radius_mm,
                              const RunControl& control, StageProgress& progress) const;
};

double HeatDiffusion::damping_factor(double lambda, double radius_mm) {
  const double t = radius_mm * radius_mm / 2.0;
  return std::pow(1.0 + t * lambda / kSubsteps, -kSubsteps);
}

HeatDiffusion::HeatDiffusion(const TriangleMesh& mesh_mm, HeatSolver solver)
    : HeatDiffusion(mesh_mm, build_vertex_adjacency(mesh_mm.vertex_count(), mesh_mm.triangles),
                    solver) {}

namespace {

/// The vertices in breadth-first order over the mesh (Cuthill-McKee without its degree sort),
/// one component after another. Neighbours get near rows, so every pass over the matrix reads
/// the fields nearly in order: on the bunny subdivided twice, with the vertices in the order
/// subdivision leaves them, the blurs of a job ran 2.3 times faster (blur_bench, 1 thread).
std::vector<std::uint32_t> breadth_first_vertices(const VertexAdjacency& adjacency) {
  const std::size_t n = adjacency.vertex_count();
  std::vector<std::uint32_t> order;
  order.reserve(n);
  std::vector<bool> seen(n, false);
  for (std::size_t seed = 0; seed < n; ++seed) {
    if (seen[seed]) continue;
    seen[seed] = true;
    order.push_back(static_cast<std::uint32_t>(seed));
    for (std::size_t head = order.size() - 1; head < order.size(); ++head)
      for (const std::uint32_t w : adjacency.neighbors_of(order[head]))
        if (!seen[w]) {
          seen[w] = true;
          order.push_back(w);
        }
  }
  return order;
}

/// The mesh with vertex vertex_of[r] renumbered r.
TriangleMesh in_row_order(const TriangleMesh& mesh, std::span<const std::uint32_t> vertex_of,
                          std::span<const std::uint32_t> row_of) {
  TriangleMesh rows;
  rows.positions.resize(vertex_of.size());
  for (std::size_t r = 0; r < vertex_of.size(); ++r)
    rows.positions[r] = mesh.positions[vertex_of[r]];
  rows.triangles.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles)
    rows.triangles.push_back({row_of[t[0]], row_of[t[1]], row_of[t[2]]});
  return rows;
}

}  // namespace

HeatDiffusion::HeatDiffusion(const TriangleMesh& mesh_mm, const VertexAdjacency& adjacency,
                             HeatSolver solver)
    : impl_(std::make_unique<Impl>()) {
  const std::size_t n = mesh_mm.vertex_count();
  if (adjacency.vertex_count() != n)
    throw Error("HeatDiffusion: adjacency has " + std::to_string(adjacency.vertex_count()) +
                " vertices, the mesh " + std::to_string(n));
  impl_->vertex_of = breadth_first_vertices(adjacency);
  impl_->row_of.resize(n);
  for (std::size_t r = 0; r < n; ++r)
    impl_->row_of[impl_->vertex_of[r]] = static_cast<std::uint32_t>(r);
  {
    const TriangleMesh rows = in_row_order(mesh_mm, impl_->vertex_of, impl_->row_of);
    impl_->laplacian = build_cotan_laplacian(rows, build_vertex_adjacency(n, rows.triangles));
  }
  impl_->areas.resize(n);
  for (std::size_t v = 0; v < n; ++v) impl_->areas[v] = impl_->laplacian.areas[impl_->row_of[v]];
  impl_->mass = impl_->laplacian.areas;
  for (double& m : impl_->mass)
    if (!(m > 0.0)) m = 1.0;
  impl_->solver = solver;
  impl_->lambda_max = heat_spectrum_bound(impl_->laplacian, impl_->mass);
}

HeatDiffusion::~HeatDiffusion() = default;
HeatDiffusion::HeatDiffusion(HeatDiffusion&&) noexcept = default;
HeatDiffusion& HeatDiffusion::operator=(HeatDiffusion&&) noexcept = default;

std::span<const double> HeatDiffusion::vertex_areas() const {
  return impl_->areas;
}

namespace {

// One backward Euler substep (M + tau L) u = M u_prev, as the conjugate-gradient solver sees it.
class HeatStep {
 public:
  HeatStep(const CotanLaplacian& laplacian, std::span<const double> mass, double tau)
      : L_(laplacian),
        mass_(mass),
        tau_(tau),
        diagonal_(mass.size()),
        inverse_diagonal_(mass.size()),
        rhs_(mass.size()) {
    for (std::size_t i = 0; i < mass.size(); ++i) {
      diagonal_[i] = mass[i] + tau * L_.diagonal[i];
      inverse_diagonal_[i] = 1.0 / diagonal_[i];
      total_mass_ += mass[i];
    }
  }

  double total_mass() const { return total_mass_; }

  SpdSystem system() const {
    return {.multiply =
                [this](std::size_t begin, std::size_t end, std::span<const double> p,
                       std::span<double> q) {
                  for (std::size_t i = begin; i < end; ++i)
                    q[i] = diagonal_[i] * p[i] - tau_ * coupled(p, i);
                },
            .inverse_diagonal = inverse_diagonal_,
            .rhs = rhs_};
  }

  /// Sets the right-hand side M u_prev for the start x = u_prev and returns its residual in r.
  /// That residual is exactly -tau L u_prev: no cancellation, and a constant field needs no
  /// iteration.
  void start_from(std::span<const double> x, std::span<double> r) {
    blocked_for(x.size(), [&](std::size_t begin, std::size_t end) {
      for (std::size_t i = begin; i < end; ++i) {
        rhs_[i] = mass_[i] * x[i];
        r[i] = -tau_ * (L_.diagonal[i] * x[i] - coupled(x, i));
      }
    });
  }

 private:
  // Row i of L x without its diagonal part: sum_j w_ij x_j.
  double coupled(std::span<const double> x, std::size_t i) const {
    const std::uint32_t* col = L_.pattern.neighbors.data() + L_.pattern.offsets[i];
    const float* w = L_.weights.data() + L_.pattern.offsets[i];
    const std::uint32_t count = L_.pattern.offsets[i + 1] - L_.pattern.offsets[i];
    double sum = 0.0;
    for (std::uint32_t e = 0; e < count; ++e) sum += w[e] * x[col[e]];
    return sum;
  }

  const CotanLaplacian& L_;
  std::span<const double> mass_;
  double tau_;
  std::vector<double> diagonal_, inverse_diagonal_, rhs_;
  double total_mass_ = 0.0;
};

// sum(M x) = sum((M + tau L) x) = sum(b - r), since L's columns sum to zero: shifting by the
// mean residual per unit area restores the area-weighted mean to rounding, whatever the
// stopping tolerance left.
void restore_area_mean(std::span<double> x, std::span<const double> r, double total_mass) {
  const std::size_t n = x.size();
  const double shift = blocked_sum(n,
                                   [&](std::size_t begin, std::size_t end) {
                                     double s = 0.0;
                                     for (std::size_t i = begin; i < end; ++i) s += r[i];
                                     return s;
                                   }) /
                       total_mass;
  blocked_for(n, [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) x[i] += shift;
  });
}

}  // namespace

std::vector<double> HeatDiffusion::Impl::cg_blur(std::span<const float> field, double radius_mm,
                                                 const RunControl& control,
                                                 StageProgress& progress) const {
  std::vector<double> x(field.begin(), field.end());
  if (radius_mm == 0.0) return x;
  HeatStep step(laplacian, mass, radius_mm * radius_mm / 2.0 / kSubsteps);
  const SpdSystem system = step.system();
  std::vector<double> r(x.size());
  for (int k = 0; k < kSubsteps; ++k) {
    step.start_from(x, r);
    const ConjugateGradientResult solved = conjugate_gradient(system, x, r, kCgOptions, control);
    if (!solved.converged)
      throw SolverError("heat diffusion: conjugate gradients did not converge in " +
                        std::to_string(kCgOptions.max_iterations) +
                        " iterations (relative residual " +
                        std::to_string(solved.relative_residual) + ")");
    restore_area_mean(x, r, step.total_mass());
    progress.advance(1);
  }
  return x;
}

std::vector<double> HeatDiffusion::Impl::series(std::span<const BlurTerm> terms) const {
  if (solver == HeatSolver::conjugate_gradient) return {};
  double weights = 0.0;
  for (const BlurTerm& term : terms) weights += std::abs(term.weight);
  const auto damping = [&](double lambda) {
    double sum = 0.0;
    for (const BlurTerm& term : terms)
      sum += term.weight * HeatDiffusion::damping_factor(lambda, term.radius_mm);
    return sum;
  };
  return chebyshev_series(damping, lambda_max, kPolynomialTolerance * std::max(weights, 1e-300),
                          kMaxPolynomialDegreePerTerm * static_cast<int>(terms.size()));
}

int HeatDiffusion::polynomial_degree(std::span<const BlurTerm> terms) const {
  for (const BlurTerm& term : terms) check_radius(term.radius_mm);
  const std::vector<double> c = impl_->series(terms);
  return c.empty() ? 0 : static_cast<int>(c.size()) - 1;
}

std::vector<float> HeatDiffusion::blur(std::span<const float> field, double radius_mm,
                                       const RunControl& control) const {
  const BlurTerm term{.radius_mm = radius_mm, .weight = 1.0};
  return std::move(blur_fields(std::span(&field, 1), std::span(&term, 1), control).front());
}

namespace {

/// The scheme keeps a field within its range (M + tau L is an M-matrix), and so does a sum of
/// blurs with non-negative weights within the weighted range: clamping the polynomial's
/// overshoot there only moves values towards the scheme's.
void clamp_to_input_range(std::vector<double>& u, std::span<const float> field,
                          std::span<const BlurTerm> terms) {
  double weights = 0.0;
  for (const BlurTerm& term : terms) {
    if (term.weight < 0) return;
    weights += term.weight;
  }
  const auto [lo, hi] = std::minmax_element(field.begin(), field.end());
  const double low = weights * *lo, high = weights * *hi;
  for (double& v : u) v = std::clamp(v, low, high);
}

}  // namespace

std::vector<std::vector<float>> HeatDiffusion::blur_fields(
    std::span<const std::span<const float>> fields, std::span<const BlurTerm> terms,
    const RunControl& control) const {
  const std::size_t n = impl_->laplacian.size();
  for (const auto& field : fields) check_field(field.size(), n, "HeatDiffusion::blur");
  for (const BlurTerm& term : terms) check_radius(term.radius_mm);
  std::vector<std::vector<float>> out(fields.size());
  std::vector<BlurTerm> active;
  double unblurred = 0.0;  // the summed weight of zero radii: those terms copy the field
  for (const BlurTerm& term : terms) {
    if (term.radius_mm > 0)
      active.push_back(term);
    else
      unblurred += term.weight;
  }
  if (active.empty() || n == 0) {
    for (std::size_t f = 0; f < fields.size(); ++f)
      for (const float v : fields[f]) out[f].push_back(static_cast<float>(unblurred * v));
    return out;
  }

  // Into the solver's row order.
  std::vector<std::vector<float>> rows(fields.size(), std::vector<float>(n));
  for (std::size_t f = 0; f < fields.size(); ++f)
    for (std::size_t r = 0; r < n; ++r) rows[f][r] = fields[f][impl_->vertex_of[r]];
  const std::vector<std::span<const float>> row_fields(rows.begin(), rows.end());

  const std::vector<double> c = impl_->series(active);
  const std::size_t groups = (fields.size() + 2) / 3;
  StageProgress progress(control, Stage::scattering,
                         c.empty() ? kSubsteps * active.size() * fields.size()
                                   : std::max<std::size_t>(1, (c.size() - 1) * groups));
  with_thread_budget(control.threads, [&] {
    std::vector<std::vector<double>> blurred;
    if (!c.empty()) {
      blurred =
          apply_chebyshev(impl_->laplacian, impl_->mass, impl_->lambda_max, c, row_fields, [&] {
            control.checkpoint();
            progress.advance(1);
          });
      for (std::size_t f = 0; f < fields.size(); ++f)
        clamp_to_input_range(blurred[f], fields[f], active);
    } else {
      for (const auto& field : row_fields) {
        std::vector<double> sum(n, 0.0);
        for (const BlurTerm& term : active) {
          const std::vector<double> u = impl_->cg_blur(field, term.radius_mm, control, progress);
          for (std::size_t i = 0; i < n; ++i) sum[i] += term.weight * u[i];
        }
        blurred.push_back(std::move(sum));
      }
    }
    for (std::size_t f = 0; f < fields.size(); ++f) {
      out[f].resize(n);
      for (std::size_t i = 0; i < n; ++i)
        out[f][i] = static_cast<float>(blurred[f][impl_->row_of[i]] + unblurred * fields[f][i]);
    }
    return 0;
  });
  progress.finish();
  return out;
}

std::vector<float> simulate_scattering(const TriangleMesh& mesh_mm,
                                       const VertexAdjacency& adjacency,
                                       std::span<const float> field,
                                       const ScatteringOptions& options,
                                       const RunControl& control) {
  switch (options.model) {
    case ScatteringOptions::Model::laplacian:
      return laplacian_diffusion(adjacency, field, options.iterations, control);
    case ScatteringOptions::Model::heat:
      check_field(field.size(), mesh_mm.vertex_count(), "simulate_scattering");
      return with_thread_budget(control.threads, [&] {
        return HeatDiffusion(mesh_mm, adjacency).blur(field, options.radius_mm, control);
      });
  }
  throw ParamError("scattering.model", "unknown model");
}

}  // namespace countershade
