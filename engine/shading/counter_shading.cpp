#include "engine/shading/counter_shading.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "engine/base/errors.h"

namespace countershade {
namespace {

/// Below this spread d is taken as constant: far under an 8-bit grey step of any AO.
constexpr float kConstantSpread = 1e-6f;

/// The p-quantile of |d| (the smallest value with at least a fraction p of |d| at or below).
float percentile_of_magnitude(std::span<const float> d, double p) {
  std::vector<float> magnitude(d.size());
  std::transform(d.begin(), d.end(), magnitude.begin(), [](float v) { return std::abs(v); });
  const auto rank = static_cast<std::size_t>(std::ceil(p * static_cast<double>(d.size())));
  const std::size_t k = std::clamp<std::size_t>(rank, 1, d.size()) - 1;
  std::nth_element(magnitude.begin(), magnitude.begin() + static_cast<std::ptrdiff_t>(k),
                   magnitude.end());
  const float value = magnitude[k];
  return value > 0 ? value : *std::max_element(magnitude.begin(), magnitude.end());
}

}  // namespace

ShadingAmplitude shading_amplitude_from_string(std::string_view name) {
  if (name == "percentile") return ShadingAmplitude::percentile;
  if (name == "balanced") return ShadingAmplitude::balanced;
  throw ParamError("amplitude",
                   "must be percentile or balanced, got \"" + std::string(name) + "\"");
}

std::string_view shading_amplitude_name(ShadingAmplitude amplitude) {
  return amplitude == ShadingAmplitude::balanced ? "balanced" : "percentile";
}

CounterShade counter_shade(std::span<const float> ao, std::span<const float> blurred,
                           const ShadingOptions& options) {
  if (ao.size() != blurred.size())
    throw Error("counter_shade: " + std::to_string(ao.size()) + " AO values but " +
                std::to_string(blurred.size()) + " blurred ones");
  if (!options.base_colors.empty() && options.base_colors.size() != ao.size())
    throw Error("counter_shade: " + std::to_string(options.base_colors.size()) +
                " base colours for " + std::to_string(ao.size()) + " vertices");
  if (!std::isfinite(options.strength) || options.strength < 0)
    throw ParamError("strength", "must be a non-negative number");
  if (!(options.percentile > 0 && options.percentile <= 1))
    throw ParamError("percentile", "must be in (0, 1]");

  CounterShade out;
  const std::size_t n = ao.size();
  out.difference.resize(n);
  for (std::size_t i = 0; i < n; ++i) out.difference[i] = ao[i] - blurred[i];
  out.colors.resize(n);
  if (n == 0) return out;

  // The gain per vertex: strength / N, N the percentile of |d| or the vertex's blurred value.
  const bool balanced = options.amplitude == ShadingAmplitude::balanced;
  double uniform_gain = 0.0;
  if (!balanced) {
    const auto [lo, hi] = std::minmax_element(out.difference.begin(), out.difference.end());
    if (*hi - *lo > kConstantSpread)
      out.normaliser = percentile_of_magnitude(out.difference, options.percentile);
    uniform_gain = out.normaliser > 0 ? options.strength / out.normaliser : 0.0;
  }

  for (std::size_t i = 0; i < n; ++i) {
    const Color3f& c = options.base_colors.empty() ? options.base_color : options.base_colors[i];
    const double gain = !balanced        ? uniform_gain
                        : blurred[i] > 0 ? options.strength / blurred[i]
                                         : 0.0;
    const double factor = 1.0 + gain * out.difference[i];
    bool clamped = false;
    auto channel = [&](float base) {
      const double v = base * factor;
      clamped = clamped || v < 0.0 || v > 1.0;
      return static_cast<float>(std::clamp(v, 0.0, 1.0));
    };
    out.colors[i] = {channel(c.r), channel(c.g), channel(c.b)};
    out.clamped_vertices += clamped;
  }
  out.clipped_fraction = static_cast<double>(out.clamped_vertices) / static_cast<double>(n);
  return out;
}

}  // namespace countershade
