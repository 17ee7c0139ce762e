#include "engine/shading/detail_score.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "engine/base/errors.h"

namespace countershade {
namespace {

void check_size(std::size_t got, std::size_t want, const char* what) {
  if (got != want)
    throw Error(std::string("detail_score: ") + what + " has " + std::to_string(got) +
                " values for " + std::to_string(want) + " vertices");
}

/// The area-weighted sum of squares.
double weighted_square(std::span<const double> area, std::span<const float> f) {
  double sum = 0;
  for (std::size_t v = 0; v < f.size(); ++v) sum += area[v] * double(f[v]) * f[v];
  return sum;
}

}  // namespace

namespace {

/// The score of inputs at points of these areas, the band's blurs from low_pass.
DetailScore score(std::span<const double> area, const DetailScoreInputs& in,
                  const DetailLowPass& low_pass) {
  const std::size_t n = area.size();
  std::vector<float> opaque(n), plain_minus_opaque(n), enhanced_minus_opaque(n);
  bool enhanced_is_plain = true;
  for (std::size_t v = 0; v < n; ++v) {
    const float base = in.base_colors.empty() ? in.base_albedo : luminance(in.base_colors[v]);
    const float albedo = luminance(in.colors[v]);
    opaque[v] = base * in.ao[v];
    plain_minus_opaque[v] = base * in.shading[v] - opaque[v];
    enhanced_minus_opaque[v] = albedo * in.shading[v] - opaque[v];
    enhanced_is_plain = enhanced_is_plain && albedo == base;
  }
  // The three high-passes h(f) = f - G(f) from one call, so that the solver passes over the
  // mesh once for all of them.
  std::vector<std::span<const float>> fields{opaque, plain_minus_opaque};
  if (!enhanced_is_plain) fields.emplace_back(enhanced_minus_opaque);
  const std::vector<std::vector<float>> low = low_pass(fields);
  std::vector<float>* highs[] = {&opaque, &plain_minus_opaque, &enhanced_minus_opaque};
  for (std::size_t f = 0; f < fields.size(); ++f)
    for (std::size_t v = 0; v < n; ++v) (*highs[f])[v] -= low[f][v];

  DetailScore score;
  score.band_mm = in.band_mm;
  const double reference = weighted_square(area, opaque);
  // Below this the opaque shading has no fine detail, up to float rounding of its values.
  constexpr double kNoDetail = 1e-18;
  double total_area = 0;
  for (const double a : area) total_area += a;
  if (!(reference > kNoDetail * total_area)) return score;
  score.plain_error = std::sqrt(weighted_square(area, plain_minus_opaque) / reference);
  score.enhanced_error = enhanced_is_plain
                             ? score.plain_error
                             : std::sqrt(weighted_square(area, enhanced_minus_opaque) / reference);
  score.plain = std::max(0.0, 1.0 - score.plain_error);
  score.enhanced = std::max(0.0, 1.0 - score.enhanced_error);
  return score;
}

}  // namespace

DetailScore detail_score(const TriangleMesh& mesh_mm, const DetailScoreInputs& in,
                         const RunControl& control, const HeatDiffusion* heat) {
  const std::size_t n = mesh_mm.vertex_count();
  check_size(in.ao.size(), n, "ao");
  check_size(in.shading.size(), n, "shading");
  check_size(in.colors.size(), n, "colors");
  if (!in.base_colors.empty()) check_size(in.base_colors.size(), n, "base_colors");
  if (!(in.band_mm > 0)) throw Error("detail_score: the band must be positive");

  std::optional<HeatDiffusion> own_heat;
  const HeatDiffusion& solver = heat ? *heat : own_heat.emplace(mesh_mm);
  const BlurTerm band{.radius_mm = in.band_mm, .weight = 1.0};
  return score(solver.vertex_areas(), in, [&](std::span<const std::span<const float>> fields) {
    return solver.blur_fields(fields, std::span(&band, 1), control);
  });
}

DetailScore texture_detail_score(std::span<const double> area_mm2, std::span<const float> ao,
                                 std::span<const float> shading,
                                 std::span<const Color3f> base_colors, std::span<const float> gain,
                                 const DetailLowPass& low_pass, double band_mm) {
  const std::size_t n = area_mm2.size();
  check_size(ao.size(), n, "ao");
  check_size(shading.size(), n, "shading");
  check_size(base_colors.size(), n, "base_colors");
  check_size(gain.size(), n, "gain");
  if (!(band_mm > 0)) throw Error("detail_score: the band must be positive");
  std::vector<Color3f> printed(n);
  const auto channel = [](float c, float g) { return std::clamp(c * g, 0.0f, 1.0f); };
  for (std::size_t v = 0; v < n; ++v) {
    const Color3f& c = base_colors[v];
    printed[v] = {channel(c.r, gain[v]), channel(c.g, gain[v]), channel(c.b, gain[v])};
  }
  DetailScoreInputs inputs;
  inputs.ao = ao;
  inputs.shading = shading;
  inputs.colors = printed;
  inputs.base_colors = base_colors;
  inputs.band_mm = band_mm;
  return score(area_mm2, inputs, low_pass);
}

}  // namespace countershade
