#include "engine/geometry/print_estimate.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <nlohmann/json.hpp>

#include "engine/base/errors.h"
#include "engine/geometry/vertex_adjacency.h"

namespace countershade {

const PrinterModel& z450() {
  static const PrinterModel model;
  return model;
}

bool PrinterModel::prints_layer(double layer_mm) const {
  return std::any_of(layer_choices_mm.begin(), layer_choices_mm.end(),
                     [&](double choice) { return std::abs(layer_mm - choice) <= 1e-9 * choice; });
}

PrintEstimate estimate_print(double height_mm, double layer_mm, const PrinterModel& model) {
  if (!std::isfinite(height_mm) || height_mm < 0)
    throw ParamError("height_mm", "must be a non-negative number of millimetres");
  if (!model.prints_layer(layer_mm)) {
    std::string choices;
    for (const double choice : model.layer_choices_mm)
      choices += (choices.empty() ? "" : " or ") + std::to_string(choice);
    throw ParamError("layer_mm", "the " + model.name + " prints layers of " + choices + " mm");
  }

  PrintEstimate e;
  e.height_mm = height_mm;
  e.layer_mm = layer_mm;
  // A relative epsilon so that an exact multiple (10.2 mm at 0.102) is not rounded up by the
  // division's last bit, while 10 mm at 0.102 (98.04 layers) still needs 99.
  e.layers = static_cast<long>(std::ceil(height_mm / layer_mm * (1.0 - 1e-12)));
  const auto layers = static_cast<double>(e.layers);
  e.minutes_nominal = layers / model.layers_per_minute_nominal;
  e.minutes_fastest = layers / model.layers_per_minute_max;
  e.minutes_slowest = layers / model.layers_per_minute_min;
  e.drying_minutes = model.drying_minutes;
  return e;
}

PartMeasures measure_part(const TriangleMesh& mesh_mm) {
  // Signed tetrahedra against the origin: the enclosed volume for a closed, outward mesh.
  double six_volume = 0, twice_area = 0;
  for (const Triangle& t : mesh_mm.triangles) {
    const Vec3d a(mesh_mm.positions[t[0]]), b(mesh_mm.positions[t[1]]), c(mesh_mm.positions[t[2]]);
    six_volume += dot(a, cross(b, c));
    twice_area += norm(cross(b - a, c - a));
  }
  PartMeasures m;
  m.volume_cm3 = six_volume / 6.0 / 1000.0;
  m.area_mm2 = twice_area / 2.0;
  const EdgeStatistics edges = edge_statistics(mesh_mm.vertex_count(), mesh_mm.triangles);
  m.closed =
      !mesh_mm.triangles.empty() && edges.boundary_edges == 0 && edges.non_manifold_edges == 0;
  return m;
}

nlohmann::json print_estimate_json(const PrintEstimate& e) {
  return {{"layer_mm", e.layer_mm},
          {"layers", e.layers},
          {"print_minutes",
           {{"nominal", e.minutes_nominal},
            {"fastest", e.minutes_fastest},
            {"slowest", e.minutes_slowest}}},
          {"drying_minutes", e.drying_minutes}};
}

}  // namespace countershade
