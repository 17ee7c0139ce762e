#pragma once
// Print estimates from a printer profile (engine/printers/printer_profile.h): layers from the
// height and the layer thickness, minutes at the profile's slowest, nominal and fastest speed,
// and its drying or cooling time before the part can be taken out. On the Z450 (2 to 4 layers a
// minute, nominal 3.3) a 10 mm part at 0.102 mm is 99 layers, 30 minutes. Part measures (volume,
// area) come from the placed mesh in millimetres.

#include <span>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "engine/base/mesh.h"
#include "engine/printers/builtin_profiles.h"
#include "engine/printers/printer_profile.h"

namespace countershade {

struct PrintEstimate {
  double height_mm = 0;
  double layer_mm = 0;
  long layers = 0;  // ceil(height / layer)
  double minutes_nominal = 0;
  double minutes_fastest = 0;  // at the profile's fastest speed
  double minutes_slowest = 0;  // at its slowest
  double drying_minutes = 0;   // the profile's post_print_minutes
};

/// Layers stack to layers x layer_mm; a speed in mm per hour is applied to that stack. Throws
/// ParamError("layer_mm") when the layer is not one of the profile's choices.
PrintEstimate estimate_print(double height_mm, double layer_mm,
                             const PrinterProfile& profile = default_profile());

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
