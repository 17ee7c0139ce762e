#pragma once
// A printer profile: what sizing, estimates, the layer check, the page and the job ticket need
// to know about one printer model. The built-in ones (builtin_profiles.h) carry the makers'
// published figures (deploy/printers.md); a lab may define its own in the printer config as
// JSON, read by profile_from_json:
//
// {"name": "lab-cjp",                      1..64 characters of [A-Za-z0-9._-]
//  "description": "ProJet CJP 660Pro",      optional
//  "volume_mm": [254, 381, 203],            build volume X, Y, Z in mm, each in (0, 10000]
//  "layer_mm": [0.1],                       layer thicknesses the printer offers, the default first
//  "speed": {"layers_per_minute": [2, 3.3, 4]}   slowest, nominal, fastest
//        or {"mm_per_hour": [28, 28, 28]},       vertical build speed, slowest, nominal, fastest
//  "post_print_minutes": 90,                drying or cooling before the part can be taken out
//  "formats": ["vrml", "ply"]}              colour files it accepts, preferred first
//
// Errors are ParamError naming the field path ("printers[0].model.speed.mm_per_hour").

#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "engine/io/output_format.h"
#include "engine/printers/build_volume.h"

namespace countershade {

/// How fast a printer builds in Z. Powder printers like the Z450 are quoted in layers per minute
/// (the time per layer hardly depends on its thickness); the makers of current printers quote a
/// vertical build speed in mm per hour. slowest <= nominal <= fastest, all positive.
struct PrintSpeed {
  enum class Unit { layers_per_minute, mm_per_hour };
  Unit unit = Unit::layers_per_minute;
  double slowest = 0, nominal = 0, fastest = 0;

  bool operator==(const PrintSpeed&) const = default;
};

/// "layers_per_minute", "mm_per_hour": the keys of a profile's "speed".
std::string_view speed_unit_name(PrintSpeed::Unit unit);

struct PrinterProfile {
  std::string name;         // what configs and job params call it: "z450"
  std::string description;  // for people: "ZCorp ZPrinter 450"
  BuildVolume volume;
  std::vector<double> layer_choices_mm;  // the first is the default
  PrintSpeed speed;
  /// Minutes between the last layer and a part that can be taken out: drying for powder
  /// printers, cooling for fused ones.
  double post_print_minutes = 0;
  std::vector<OutputFormat> formats;  // preferred first; never empty

  /// Whether layer_mm is one of layer_choices_mm (to a relative 1e-9).
  bool prints_layer(double layer_mm) const;
  /// "0.102 or 0.089".
  std::string layer_choices_text() const;

  bool operator==(const PrinterProfile&) const = default;
};

/// 1..64 characters of [A-Za-z0-9._-]: safe in URLs and file names. Profile names and printer
/// names (printer/printer_config.h) follow this rule.
bool is_plain_name(std::string_view name);

/// A profile's name must be plain (is_plain_name); throws ParamError(field).
void check_profile_name(std::string_view name, const std::string& field);

/// A user-defined profile as above; `at` is the field path of the object ("profiles[0]").
/// Throws ParamError naming the field, e.g. at + ".volume_mm".
PrinterProfile profile_from_json(const nlohmann::json& json, const std::string& at);

/// The JSON profile_from_json reads back to the same profile.
nlohmann::json profile_to_json(const PrinterProfile& profile);

}  // namespace countershade
