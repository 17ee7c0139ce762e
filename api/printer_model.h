#pragma once
// A printer profile as the API shows it (GET /api/v1/printer-models, and each printer of
// GET /api/v1/printers): its limits in mm and, as IPP 3D printing does (PWG 5100.21,
// printer-volume-supported), in hundredths of a millimetre.
//   {"name", "description", "volume_mm": {"x", "y", "z"},
//    "printer-volume-supported": {"x-dimension", "y-dimension", "z-dimension"},
//    "layer_mm": [...], "formats": [...], "speed": {"unit", "slowest", "nominal", "fastest"},
//    "post_print_minutes"}

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace countershade::api {

struct PrinterModel {
  std::string name;
  std::string description;
  double volume_x_mm = 0, volume_y_mm = 0, volume_z_mm = 0;
  std::vector<double> layer_choices_mm;  // the default first
  std::vector<std::string> formats;      // "vrml", "ply", "3mf", "obj", preferred first
  std::string speed_unit;                // "layers_per_minute" or "mm_per_hour"
  double speed_slowest = 0, speed_nominal = 0, speed_fastest = 0;
  double post_print_minutes = 0;
};

/// mm in hundredths, rounded to the nearest: IPP's unit for printer-volume-supported.
long hundredths_of_mm(double mm);

void to_json(nlohmann::json& json, const PrinterModel& model);

}  // namespace countershade::api
