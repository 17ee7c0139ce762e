#include "engine/calibration/plate_model.h"

#include <algorithm>

#include "engine/ao/ray_scene.h"
#include "engine/geometry/vertex_normals.h"
#include "engine/shading/convexity_glow.h"

namespace countershade {

PlateModel::PlateModel(const CalibrationPlate& plate, const PlateModelOptions& options,
                       const RunControl& control)
    : top_(plate_top(plate)), glow_(options.glow) {
  // The top alone: the walls and bottom lie below it and never occlude or shade it.
  normals_ = vertex_normals(top_.mesh, NormalWeighting::angle);
  const RayScene scene(shared_ray_device(), top_.mesh.positions, top_.mesh.triangles);
  AoOptions ao;
  ao.rays = options.rays;
  ao.lighting = options.lighting;
  ao_ = countershade::ambient_occlusion(scene, top_.mesh.positions, normals_, ao, control);
  heat_.emplace(top_.mesh);
}

std::vector<float> PlateModel::shading(double radius_mm, const RunControl& control) const {
  std::vector<float> blurred = heat_->blur(ao_, radius_mm, control);
  if (!glow_) return blurred;
  const std::vector<float> glow =
      convexity_glow(top_.mesh, normals_, *heat_, radius_mm, {}, control);
  return print_shading(blurred, glow);
}

double PlateModel::at(std::span<const float> field, double x_mm, double y_mm) const {
  const auto cell = [](const std::vector<double>& grid, double v) {
    const auto it = std::upper_bound(grid.begin(), grid.end(), v);
    const std::size_t i =
        std::clamp<std::size_t>(static_cast<std::size_t>(it - grid.begin()), 1, grid.size() - 1);
    const double t = std::clamp((v - grid[i - 1]) / (grid[i] - grid[i - 1]), 0.0, 1.0);
    return std::pair(i - 1, t);
  };
  const auto [c, tx] = cell(top_.xs, x_mm);
  const auto [r, ty] = cell(top_.ys, y_mm);
  const auto f = [&](std::size_t cc, std::size_t rr) { return field[top_.index(cc, rr)]; };
  return (1 - ty) * ((1 - tx) * f(c, r) + tx * f(c + 1, r)) +
         ty * ((1 - tx) * f(c, r + 1) + tx * f(c + 1, r + 1));
}

}  // namespace countershade
