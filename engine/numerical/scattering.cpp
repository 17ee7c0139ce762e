#include "engine/numerical/scattering.h"

#include <cmath>
#include <string>

#include "engine/base/errors.h"
#include "engine/base/thread_budget.h"
#include "engine/numerical/conjugate_gradient.h"
#include "engine/numerical/cotan_laplacian.h"
#include "engine/numerical/detail/blocked_loops.h"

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
};

double HeatDiffusion::damping_factor(double lambda, double radius_mm) {
  const double t = radius_mm * radius_mm / 2.0;
  return std::pow(1.0 + t * lambda / kSubsteps, -kSubsteps);
}

HeatDiffusion::HeatDiffusion(const TriangleMesh& mesh_mm)
    : HeatDiffusion(mesh_mm, build_vertex_adjacency(mesh_mm.vertex_count(), mesh_mm.triangles)) {}

HeatDiffusion::HeatDiffusion(const TriangleMesh& mesh_mm, const VertexAdjacency& adjacency)
    : impl_(std::make_unique<Impl>()) {
  impl_->laplacian = build_cotan_laplacian(mesh_mm, adjacency);
  impl_->mass = impl_->laplacian.areas;
  for (double& m : impl_->mass)
    if (!(m > 0.0)) m = 1.0;
}

HeatDiffusion::~HeatDiffusion() = default;
HeatDiffusion::HeatDiffusion(HeatDiffusion&&) noexcept = default;
HeatDiffusion& HeatDiffusion::operator=(HeatDiffusion&&) noexcept = default;

std::span<const double> HeatDiffusion::vertex_areas() const {
  return impl_->laplacian.areas;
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

std::vector<float> HeatDiffusion::blur(std::span<const float> field, double radius_mm,
                                       const RunControl& control) const {
  const std::size_t n = impl_->laplacian.size();
  check_field(field.size(), n, "HeatDiffusion::blur");
  if (!std::isfinite(radius_mm) || radius_mm < 0)
    throw ParamError("scattering.radius_mm", "must be a non-negative number of millimetres");
  if (radius_mm == 0.0 || n == 0) return {field.begin(), field.end()};

  HeatStep step(impl_->laplacian, impl_->mass, radius_mm * radius_mm / 2.0 / kSubsteps);
  const SpdSystem system = step.system();
  std::vector<double> x(field.begin(), field.end()), r(n);
  StageProgress progress(control, Stage::scattering, kSubsteps);
  with_thread_budget(control.threads, [&] {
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
    return 0;
  });
  progress.finish();
  return {x.begin(), x.end()};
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
