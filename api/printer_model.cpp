#include "api/printer_model.h"

#include <cmath>

namespace countershade::api {

long hundredths_of_mm(double mm) {
  return std::lround(mm * 100.0);
}

void to_json(nlohmann::json& json, const PrinterModel& model) {
  json = {
      {"name", model.name},
      {"description", model.description},
      {"volume_mm", {{"x", model.volume_x_mm}, {"y", model.volume_y_mm}, {"z", model.volume_z_mm}}},
      {"printer-volume-supported",
       {{"x-dimension", hundredths_of_mm(model.volume_x_mm)},
        {"y-dimension", hundredths_of_mm(model.volume_y_mm)},
        {"z-dimension", hundredths_of_mm(model.volume_z_mm)}}},
      {"layer_mm", model.layer_choices_mm},
      {"formats", model.formats},
      {"speed",
       {{"unit", model.speed_unit},
        {"slowest", model.speed_slowest},
        {"nominal", model.speed_nominal},
        {"fastest", model.speed_fastest}}},
      {"post_print_minutes", model.post_print_minutes}};
}

}  // namespace countershade::api
