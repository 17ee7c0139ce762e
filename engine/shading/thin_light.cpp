#include "engine/shading/thin_light.h"

#include <cmath>
#include <string>

#include "engine/base/errors.h"

namespace countershade {

double thin_kept(double thickness_mm, double walk_radius_mm, const ThinLightModel& model) {
  if (!(walk_radius_mm > 0)) return 1.0;
  const double t = thickness_mm / walk_radius_mm;
  return 1.0 - model.kept_loss * std::exp(-t / model.kept_length);
}

double thin_through(double thickness_mm, double walk_radius_mm, const ThinLightModel& model) {
  if (!(walk_radius_mm > 0)) return 0.0;
  const double t = thickness_mm / walk_radius_mm;
  return model.through_gain * std::exp(-t / model.through_length);
}

double thin_reach_mm(double radius_mm, const ThinLightModel& model) {
  return model.max_thickness * radius_mm / model.gaussian_per_walk_radius;
}

std::vector<float> thin_light(std::span<const float> thickness_mm, std::span<const float> blurred,
                              std::span<const float> far_blurred, double radius_mm,
                              const ThinLightModel& model) {
  const std::size_t n = blurred.size();
  if (thickness_mm.size() != n || far_blurred.size() != n)
    throw Error("thin_light: " + std::to_string(thickness_mm.size()) + " thicknesses and " +
                std::to_string(far_blurred.size()) + " far-side values for " + std::to_string(n) +
                " vertices");
  std::vector<float> thin(n, 0.0f);
  if (!(radius_mm > 0)) return thin;
  const double walk_radius = radius_mm / model.gaussian_per_walk_radius;
  for (std::size_t v = 0; v < n; ++v) {
    const double t = thickness_mm[v];
    if (!std::isfinite(t)) continue;  // no far side: a thick or open part
    const double value = (thin_kept(t, walk_radius, model) - 1.0) * blurred[v] +
                         thin_through(t, walk_radius, model) * far_blurred[v];
    thin[v] = static_cast<float>(value);
  }
  return thin;
}

}  // namespace countershade
