#pragma once
// Print estimates for a powder printer (ZCorp Z450 figures from the paper, section 4): layers
// from the height and the layer thickness, minutes at 2 to 4 layers per minute (nominal 3.3,
// so that a 10 mm part at 0.102 mm is about 30 minutes), and the drying time before the part
// can be taken out. Part measures (volume, area) come from the placed mesh in millimetres.

#include <span>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "engine/base/mesh.h"
#include "engine/geometry/print_size.h"

namespace countershade {

struct PrinterModel {
  std::string name = "z450";
  BuildVolume volume;
  std::vector<double> layer_choices_mm{0.102, 0.089};  // the first is the default
  double layers_per_minute_min = 2.0;
  double layers_per_minute_nominal = 3.3;
  double layers_per_minute_max = 4.0;
  double drying_minutes = 90.0;

  /// Whether layer_mm is one of layer_choices_mm (to a relative 1e-9).
  bool prints_layer(double layer_mm) const;
};

/// The Z450 as described in the paper.
const PrinterModel& z450();

struct PrintEstimate {
  double height_mm = 0;
  double layer_mm = 0;
  long layers = 0;  // ceil(height / layer)
  double minutes_nominal = 0;
  double minutes_fastest = 0;  // at layers_per_minute_max
  double minutes_slowest = 0;  // at layers_per_minute_min
  double drying_minutes = 0;
};

/// Throws ParamError("layer_mm") when the layer is not one of the model's choices.
PrintEstimate estimate_print(double height_mm, double layer_mm, const PrinterModel& model = z450());

/// The estimate as reports show it: layer_mm, layers, print_minutes {nominal, fastest,
/// slowest} and drying_minutes (the height is the caller's to name).
nlohmann::json print_estimate_json(const PrintEstimate& estimate);

struct PartMeasures {
  double volume_cm3 = 0;  // signed-volume sum; meaningful for closed meshes
  double area_mm2 = 0;
  bool closed = false;  // every edge has exactly two faces
};

PartMeasures measure_part(const TriangleMesh& mesh_mm);

}  // namespace countershade
