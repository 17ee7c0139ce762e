#include "engine/shading/detail_score.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "engine/base/errors.h"
#include "engine/geometry/vertex_adjacency.h"

namespace countershade {
namespace {

void check_size(std::size_t got, std::size_t want, const char* what) {
  if (got != want)
    throw Error(std::string("detail_score: ") + what + " has " + std::to_string(got) +
                " values for " + std::to_string(want) + " vertices");
}

/// Lumped vertex areas (a third of each incident triangle's area), the surface measure.
std::vector<double> vertex_areas(const TriangleMesh& mesh) {
  std::vector<double> area(mesh.vertex_count(), 0.0);
  for (const Triangle& t : mesh.triangles) {
    const Vec3d a(mesh.positions[t[0]]), b(mesh.positions[t[1]]), c(mesh.positions[t[2]]);
    const double third = norm(cross(b - a, c - a)) / 6.0;
    for (std::uint32_t v : t) area[v] += third;
  }
  return area;
}

/// Area-weighted Pearson correlation; 0 when either field is constant.
double weighted_correlation(std::span<const double> w, std::span<const float> x,
                            std::span<const float> y) {
  double sw = 0, sx = 0, sy = 0;
  for (std::size_t i = 0; i < w.size(); ++i) {
    sw += w[i];
    sx += w[i] * x[i];
    sy += w[i] * y[i];
  }
  if (!(sw > 0)) return 0;
  const double mx = sx / sw, my = sy / sw;
  double cxy = 0, cxx = 0, cyy = 0;
  for (std::size_t i = 0; i < w.size(); ++i) {
    const double dx = x[i] - mx, dy = y[i] - my;
    cxy += w[i] * dx * dy;
    cxx += w[i] * dx * dx;
    cyy += w[i] * dy * dy;
  }
  // Below this relative variance a field is constant up to float rounding.
  constexpr double flat = 1e-20;
  if (cxx <= flat * sw || cyy <= flat * sw) return 0;
  return std::clamp(cxy / std::sqrt(cxx * cyy), -1.0, 1.0);
}

/// The job's scattering blur, reusing or building what each model needs once.
class Blur {
 public:
  Blur(const TriangleMesh& mesh, const ScatteringOptions& options, const HeatDiffusion* heat,
       const RunControl& control)
      : options_(options), control_(control) {
    if (options.model == ScatteringOptions::Model::heat) {
      if (!heat) heat = &own_heat_.emplace(mesh);
      heat_ = heat;
    } else {
      adjacency_ = build_vertex_adjacency(mesh.vertex_count(), mesh.triangles);
    }
  }

  std::vector<float> operator()(std::span<const float> field) const {
    if (heat_) return heat_->blur(field, options_.radius_mm, control_);
    return laplacian_diffusion(adjacency_, field, options_.iterations, control_);
  }

 private:
  ScatteringOptions options_;
  const RunControl& control_;
  std::optional<HeatDiffusion> own_heat_;
  const HeatDiffusion* heat_ = nullptr;
  VertexAdjacency adjacency_;
};

std::vector<float> high_pass(std::vector<float> field, const Blur& blur) {
  const std::vector<float> low = blur(field);
  for (std::size_t v = 0; v < field.size(); ++v) field[v] -= low[v];
  return field;
}

}  // namespace

DetailScore detail_score(const TriangleMesh& mesh_mm, std::span<const float> ao,
                         std::span<const float> blurred, std::span<const Color3f> colors,
                         const ScatteringOptions& scattering, const RunControl& control,
                         const HeatDiffusion* heat, std::span<const Color3f> base_colors) {
  const std::size_t n = mesh_mm.vertex_count();
  check_size(ao.size(), n, "ao");
  check_size(blurred.size(), n, "blurred");
  check_size(colors.size(), n, "colors");
  if (!base_colors.empty()) check_size(base_colors.size(), n, "base_colors");

  // The blurs are a part of the score, not of the scattering stage: no progress reports.
  RunControl silent;
  silent.stop = control.stop;
  silent.threads = control.threads;
  const Blur blur(mesh_mm, scattering, heat, silent);

  // A uniform base: its albedo only scales O and P, so 1 stands for it, and h(O) is the
  // counter-shading difference ao - blurred that the job already computed.
  std::vector<float> base_albedo(n, 1.0f);
  if (!base_colors.empty())
    for (std::size_t v = 0; v < n; ++v) base_albedo[v] = luminance(base_colors[v]);
  std::vector<float> opaque(n), plain(n), enhanced(n);
  for (std::size_t v = 0; v < n; ++v) {
    opaque[v] = base_albedo[v] * ao[v];
    plain[v] = base_albedo[v] * blurred[v];
    enhanced[v] = luminance(colors[v]) * blurred[v];
  }
  // When E is P, or a positive multiple of it (every colour of one luminance over a uniform
  // base: strength 0), the two scores are the same number, exactly.
  bool enhanced_is_plain = enhanced == plain;
  if (base_colors.empty() && n > 0) {
    const float first = luminance(colors[0]);
    enhanced_is_plain =
        first > 0 && std::all_of(colors.begin(), colors.end(),
                                 [&](const Color3f& c) { return luminance(c) == first; });
  }

  std::vector<float> opaque_detail;
  if (base_colors.empty()) {
    opaque_detail.resize(n);
    for (std::size_t v = 0; v < n; ++v) opaque_detail[v] = ao[v] - blurred[v];
  } else {
    opaque_detail = high_pass(std::move(opaque), blur);
  }
  control.checkpoint();
  const std::vector<double> area = vertex_areas(mesh_mm);

  DetailScore score;
  score.plain = weighted_correlation(area, opaque_detail, high_pass(std::move(plain), blur));
  if (enhanced_is_plain) {
    score.enhanced = score.plain;
  } else {
    control.checkpoint();
    score.enhanced =
        weighted_correlation(area, opaque_detail, high_pass(std::move(enhanced), blur));
  }
  return score;
}

}  // namespace countershade
