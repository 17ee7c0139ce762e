#pragma once
// Simulating sub-surface scattering as a blur of a per-vertex field (paper section 3.1).
//
// laplacian: exactly eq. 1, n Jacobi iterations, each vertex replaced by the mean of its
//   neighbours' previous values. Depends on the mesh density, as the paper's does.
// heat (default): the blur is given physically, as a Gaussian of standard deviation
//   radius_mm at the printed size. It solves the heat equation du/dt = -M^-1 L u with the
//   cotangent Laplacian L and lumped vertex areas M for t = radius^2 / 2 (a Gaussian of
//   sigma = radius in the plane), by backward Euler substeps with conjugate gradients. The
//   same material therefore blurs a small copy more than a big one, and a denser scan of the
//   same shape gives the same field.

#include <memory>
#include <span>
#include <vector>

#include "engine/base/mesh.h"
#include "engine/base/run_control.h"
#include "engine/geometry/vertex_adjacency.h"

namespace countershade {

struct ScatteringOptions {
  enum class Model { heat, laplacian };
  Model model = Model::heat;
  /// Scattering radius (Gaussian sigma) in mm at the printed size. 0.5 mm is our estimate for
  /// gypsum-based powder such as ZCorp zp150; measure your material and set it.
  double radius_mm = 0.5;
  int iterations = 10;  // laplacian only
  /// heat only: the print model also adds the light that thin parts pass through
  /// (engine/shading/thin_light.h) wherever it adds the convexity glow.
  bool thin_light = false;
};

/// Eq. 1 iterated. Vertices without neighbours keep their value.
std::vector<float> laplacian_diffusion(const VertexAdjacency& adjacency,
                                       std::span<const float> field, int iterations,
                                       const RunControl& control = {});

/// One part of a weighted sum of blurs: weight x the blur of radius_mm.
struct BlurTerm {
  double radius_mm = 0.0;
  double weight = 1.0;
};

/// How HeatDiffusion evaluates its scheme; both give the scheme's answer within about 1e-5 on
/// fields in [0, 1].
enum class HeatSolver {
  /// A Chebyshev polynomial of M^-1 L (engine/numerical/heat_polynomial.h) wherever its degree
  /// stays below a cap, conjugate gradients where slivers make the spectrum too wide.
  automatic,
  /// Always the K conjugate-gradient solves (the reference the polynomial is tested against).
  conjugate_gradient,
};

/// Heat diffusion on a mesh in millimetres. Builds what can be reused once per mesh and then
/// serves several fields or radii (the previews blur many fields on one mesh).
///
/// The scheme: K = kSubsteps backward Euler steps of tau = t / K, each (M + tau L) u = M u_prev.
/// Evaluated either as solves by conjugate gradients with a Jacobi preconditioner (relative
/// residual 1e-6 in the preconditioner's norm), warm-started from u_prev, or as a polynomial
/// of M^-1 L within 1e-9 of the scheme's damping on the whole spectrum, clamped to the input's
/// range (the scheme keeps it). An eigenmode L phi = lambda M phi is
/// damped by (1 + t lambda / K)^-K instead of the exact exp(-t lambda); the absolute error of
/// that factor is at most about 0.27 / K (at t lambda = 2), 3.4 % for K = 8, and it vanishes
/// at both ends: constants are kept exactly, fine noise is removed completely. The
/// area-weighted mean sum(M u) is kept at every step (L is symmetric with zero row sums).
class HeatDiffusion {
 public:
  static constexpr int kSubsteps = 8;
  /// The factor by which the scheme damps an eigenmode of eigenvalue lambda (1/mm^2).
  static double damping_factor(double lambda, double radius_mm);

  explicit HeatDiffusion(const TriangleMesh& mesh_mm, HeatSolver solver = HeatSolver::automatic);
  /// Reuses an adjacency already built for the mesh.
  HeatDiffusion(const TriangleMesh& mesh_mm, const VertexAdjacency& adjacency,
                HeatSolver solver = HeatSolver::automatic);
  ~HeatDiffusion();
  HeatDiffusion(HeatDiffusion&&) noexcept;
  HeatDiffusion& operator=(HeatDiffusion&&) noexcept;

  std::vector<float> blur(std::span<const float> field, double radius_mm,
                          const RunControl& control = {}) const;
  /// sum_k weight_k blur(field, radius_k) for each field, with one pass over the mesh per
  /// polynomial degree for up to three fields together: cheaper than blurring one by one.
  std::vector<std::vector<float>> blur_fields(std::span<const std::span<const float>> fields,
                                              std::span<const BlurTerm> terms,
                                              const RunControl& control = {}) const;
  /// The degree of the polynomial that blur_fields uses for these terms, 0 where it uses
  /// conjugate gradients (for benchmarks and tests).
  int polynomial_degree(std::span<const BlurTerm> terms) const;
  /// Lumped vertex areas in mm^2 (one third of the incident triangle areas).
  std::span<const double> vertex_areas() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// One-off front door: the blur chosen by options. Reports Stage::scattering.
std::vector<float> simulate_scattering(const TriangleMesh& mesh_mm,
                                       const VertexAdjacency& adjacency,
                                       std::span<const float> field,
                                       const ScatteringOptions& options,
                                       const RunControl& control = {});

}  // namespace countershade
