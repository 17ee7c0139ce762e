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
  if (name == "optimised") return ShadingAmplitude::optimised;
  if (name == "balanced") return ShadingAmplitude::balanced;
  if (name == "percentile") return ShadingAmplitude::percentile;
  throw ParamError("amplitude",
                   "must be optimised, balanced or percentile, got \"" + std::string(name) + "\"");
}

std::string_view shading_amplitude_name(ShadingAmplitude amplitude) {
  switch (amplitude) {
    case ShadingAmplitude::optimised:
      return "optimised";
    case ShadingAmplitude::balanced:
      return "balanced";
    case ShadingAmplitude::percentile:
      return "percentile";
  }
  return "optimised";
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
  if (!(options.dark_fraction >= 0 && std::isfinite(options.dark_fraction)))
    throw ParamError("dark_fraction", "must be a non-negative number");

  CounterShade out;
  const std::size_t n = ao.size();
  out.difference.resize(n);
  for (std::size_t i = 0; i < n; ++i) out.difference[i] = ao[i] - blurred[i];
  out.colors.resize(n);
  if (n == 0) return out;

  // The factor on the base colour per vertex.
  double uniform_gain = 0.0;  // percentile: strength / N
  double mu = 0.0;            // optimised: the penalty weight
  if (options.amplitude == ShadingAmplitude::percentile) {
    const auto [lo, hi] = std::minmax_element(out.difference.begin(), out.difference.end());
    if (*hi - *lo > kConstantSpread)
      out.normaliser = percentile_of_magnitude(out.difference, options.percentile);
    uniform_gain = out.normaliser > 0 ? options.strength / out.normaliser : 0.0;
  } else if (options.amplitude == ShadingAmplitude::optimised) {
    double sum = 0.0;
    for (const float b : blurred) sum += std::max(0.0f, b);
    const double floor = options.dark_fraction * sum / static_cast<double>(n);
    mu = floor * floor;
    out.normaliser = static_cast<float>(floor);
  }
  auto factor_of = [&](std::size_t i) {
    const double b = blurred[i];
    const double d = out.difference[i];
    switch (options.amplitude) {
      case ShadingAmplitude::percentile:
        return 1.0 + uniform_gain * d;
      case ShadingAmplitude::balanced:
        return b > 0 ? 1.0 + options.strength * d / b : 1.0;
      case ShadingAmplitude::optimised: {
        const double target = b + options.strength * d;
        const double denominator = b * b + mu;
        return denominator > 0 ? (b * target + mu) / denominator : 1.0;
      }
    }
    return 1.0;
  };

  for (std::size_t i = 0; i < n; ++i) {
    const Color3f& c = options.base_colors.empty() ? options.base_color : options.base_colors[i];
    const double factor = factor_of(i);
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

std::vector<float> restored_occlusion(std::span<const float> ao, std::span<const float> blurred,
                                      double share) {
  if (ao.size() != blurred.size())
    throw Error("restored_occlusion: " + std::to_string(ao.size()) + " AO values but " +
                std::to_string(blurred.size()) + " blurred ones");
  std::vector<float> out(ao.size());
  for (std::size_t i = 0; i < ao.size(); ++i)
    out[i] = static_cast<float>(blurred[i] + share * (ao[i] - blurred[i]));
  return out;
}

}  // namespace countershade
