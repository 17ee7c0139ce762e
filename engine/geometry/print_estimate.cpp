#include "engine/geometry/print_estimate.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <nlohmann/json.hpp>

#include "engine/base/errors.h"
#include "engine/geometry/vertex_adjacency.h"

namespace countershade {

namespace {

/// Minutes for this many layers of layer_mm at a speed of the profile's unit.
double minutes_at(double speed, const PrintSpeed::Unit unit, double layers, double layer_mm) {
  if (unit == PrintSpeed::Unit::layers_per_minute) return layers / speed;
  return layers * layer_mm / speed * 60.0;
}

}  // namespace

PrintEstimate estimate_print(double height_mm, double layer_mm, const PrinterProfile& profile) {
  if (!std::isfinite(height_mm) || height_mm < 0)
    throw ParamError("height_mm", "must be a non-negative number of millimetres");
  if (!profile.prints_layer(layer_mm))
    throw ParamError("layer_mm", "the " + profile.name + " prints layers of " +
                                     profile.layer_choices_text() + " mm");

  PrintEstimate e;
  e.height_mm = height_mm;
  e.layer_mm = layer_mm;
  // A relative epsilon so that an exact multiple (10.2 mm at 0.102) is not rounded up by the
  // division's last bit, while 10 mm at 0.102 (98.04 layers) still needs 99.
  e.layers = static_cast<long>(std::ceil(height_mm / layer_mm * (1.0 - 1e-12)));
  const auto layers = static_cast<double>(e.layers);
  const PrintSpeed& speed = profile.speed;
  e.minutes_nominal = minutes_at(speed.nominal, speed.unit, layers, layer_mm);
  e.minutes_fastest = minutes_at(speed.fastest, speed.unit, layers, layer_mm);
  e.minutes_slowest = minutes_at(speed.slowest, speed.unit, layers, layer_mm);
  e.drying_minutes = profile.post_print_minutes;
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
