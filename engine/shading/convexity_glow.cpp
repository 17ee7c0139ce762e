#include "engine/shading/convexity_glow.h"

#include <algorithm>
#include <string>

#include "engine/base/errors.h"

namespace countershade {

std::vector<float> convexity_glow(const TriangleMesh& mesh_mm, std::span<const Vec3f> normals,
                                  const HeatDiffusion& heat, double radius_mm,
                                  const GlowModel& model, const RunControl& control) {
  const std::size_t n = mesh_mm.vertex_count();
  if (normals.size() != n)
    throw Error("convexity_glow: " + std::to_string(normals.size()) + " normals for " +
                std::to_string(n) + " vertices");
  std::vector<float> glow(n, 0.0f);
  if (n == 0 || !(radius_mm > 0)) return glow;
  const double walk_radius = radius_mm / model.gaussian_per_walk_radius;

  // S[p] per coordinate: both blurs of all three coordinate fields in one call, so the solver
  // passes over the mesh once for all of them.
  std::vector<std::vector<float>> coordinates(3, std::vector<float>(n));
  for (std::size_t v = 0; v < n; ++v)
    for (int axis = 0; axis < 3; ++axis) coordinates[axis][v] = mesh_mm.positions[v][axis];
  const std::span<const float> fields[] = {coordinates[0], coordinates[1], coordinates[2]};
  const BlurTerm parts[] = {{model.fine_sigma * walk_radius, model.fine_weight},
                            {model.coarse_sigma * walk_radius, 1.0 - model.fine_weight}};
  const std::vector<std::vector<float>> smoothed = heat.blur_fields(fields, parts, control);
  const double gain = model.gain / walk_radius;
  for (std::size_t v = 0; v < n; ++v) {
    const Vec3d offset =
        Vec3d(mesh_mm.positions[v]) - Vec3d{smoothed[0][v], smoothed[1][v], smoothed[2][v]};
    const double height = dot(offset, Vec3d(normals[v]));
    glow[v] = static_cast<float>(std::clamp(gain * height, -0.5, 1.0));
  }
  return glow;
}

std::vector<float> print_shading(std::span<const float> blurred, std::span<const float> glow,
                                 std::span<const float> thin) {
  std::vector<float> shading(blurred.begin(), blurred.end());
  const auto check = [&](std::span<const float> field, const char* what) {
    if (!field.empty() && field.size() != blurred.size())
      throw Error("print_shading: " + std::to_string(field.size()) + " " + what + " values for " +
                  std::to_string(blurred.size()) + " vertices");
  };
  check(glow, "glow");
  check(thin, "thin light");
  if (!glow.empty())
    for (std::size_t v = 0; v < shading.size(); ++v) shading[v] *= 1.0f + glow[v];
  if (!thin.empty())
    for (std::size_t v = 0; v < shading.size(); ++v)
      shading[v] = std::max(0.0f, shading[v] + thin[v]);
  return shading;
}

}  // namespace countershade
