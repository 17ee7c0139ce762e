#include "engine/printers/printer_profile.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <set>

#include <nlohmann/json.hpp>

#include "engine/base/errors.h"

namespace countershade {
namespace {

using nlohmann::json;

// A profile is a printer, not a whim: beyond these it is a typo (10 m, a 10 mm layer, a day's
// drying is 1440 minutes and a week is kMaxPostMinutes).
constexpr double kMaxVolumeMm = 10000.0;
constexpr double kMaxLayerMm = 10.0;
constexpr double kMaxPostMinutes = 7 * 24 * 60.0;
constexpr std::size_t kMaxLayerChoices = 16;

double positive_number(const json& value, const std::string& field, double max) {
  if (!value.is_number()) throw ParamError(field, "must be a number");
  const double x = value.get<double>();
  if (!(std::isfinite(x) && x > 0 && x <= max))
    throw ParamError(field, "must be in (0, " + json(max).dump() + "], got " + value.dump());
  return x;
}

const json& member(const json& object, const std::string& at, const char* key) {
  const auto it = object.find(key);
  if (it == object.end()) throw ParamError(at + "." + key, "is required");
  return *it;
}

BuildVolume volume_from(const json& value, const std::string& field) {
  if (!value.is_array() || value.size() != 3) throw ParamError(field, "must be [x, y, z] in mm");
  return {positive_number(value[0], field + "[0]", kMaxVolumeMm),
          positive_number(value[1], field + "[1]", kMaxVolumeMm),
          positive_number(value[2], field + "[2]", kMaxVolumeMm)};
}

std::vector<double> layers_from(const json& value, const std::string& field) {
  if (!value.is_array() || value.empty() || value.size() > kMaxLayerChoices)
    throw ParamError(field, "must be an array of 1 to " + std::to_string(kMaxLayerChoices) +
                                " layer thicknesses in mm, the default first");
  std::vector<double> layers;
  for (std::size_t i = 0; i < value.size(); ++i)
    layers.push_back(positive_number(value[i], field + "[" + std::to_string(i) + "]", kMaxLayerMm));
  return layers;
}

PrintSpeed speed_from(const json& value, const std::string& field) {
  if (!value.is_object() || value.size() != 1)
    throw ParamError(field, R"(must be {"layers_per_minute": [slowest, nominal, fastest]} or )"
                            R"({"mm_per_hour": [slowest, nominal, fastest]})");
  // The object's one member. (Not `*value.items().begin()`: that names a proxy that dies at
  // the end of the statement; ASan caught its key being read afterwards.)
  const auto member_it = value.begin();
  const std::string& key = member_it.key();
  const json& figures = member_it.value();
  PrintSpeed speed;
  if (key == speed_unit_name(PrintSpeed::Unit::layers_per_minute)) {
    speed.unit = PrintSpeed::Unit::layers_per_minute;
  } else if (key == speed_unit_name(PrintSpeed::Unit::mm_per_hour)) {
    speed.unit = PrintSpeed::Unit::mm_per_hour;
  } else {
    throw ParamError(field + "." + key, "unknown speed; use layers_per_minute or mm_per_hour");
  }
  const std::string at = field + "." + key;
  if (!figures.is_array() || figures.size() != 3)
    throw ParamError(at, "must be [slowest, nominal, fastest]");
  speed.slowest = positive_number(figures[0], at + "[0]", 1e6);
  speed.nominal = positive_number(figures[1], at + "[1]", 1e6);
  speed.fastest = positive_number(figures[2], at + "[2]", 1e6);
  if (!(speed.slowest <= speed.nominal && speed.nominal <= speed.fastest))
    throw ParamError(at, "must be in order: slowest <= nominal <= fastest");
  return speed;
}

OutputFormat format_from(const json& value, const std::string& field) {
  const auto format =
      value.is_string() ? parse_output_format(value.get<std::string>()) : std::nullopt;
  if (!format) {
    throw ParamError(field, "must be one of " + output_format_names() + ", got " + value.dump());
  }
  return *format;
}

std::vector<OutputFormat> formats_from(const json& value, const std::string& field) {
  if (!value.is_array() || value.empty())
    throw ParamError(field, "must be a non-empty array of file formats, preferred first");
  std::vector<OutputFormat> formats;
  for (std::size_t i = 0; i < value.size(); ++i) {
    const std::string at = field + "[" + std::to_string(i) + "]";
    const OutputFormat format = format_from(value[i], at);
    if (std::find(formats.begin(), formats.end(), format) != formats.end())
      throw ParamError(at, "names " + value[i].dump() + " twice");
    formats.push_back(format);
  }
  return formats;
}

}  // namespace

std::string_view speed_unit_name(PrintSpeed::Unit unit) {
  return unit == PrintSpeed::Unit::layers_per_minute ? "layers_per_minute" : "mm_per_hour";
}

bool PrinterProfile::prints_layer(double layer_mm) const {
  return std::any_of(layer_choices_mm.begin(), layer_choices_mm.end(),
                     [&](double choice) { return std::abs(layer_mm - choice) <= 1e-9 * choice; });
}

std::string PrinterProfile::layer_choices_text() const {
  std::string text;
  for (const double choice : layer_choices_mm)
    text += (text.empty() ? "" : " or ") + json(choice).dump();
  return text;
}

bool is_plain_name(std::string_view name) {
  return !name.empty() && name.size() <= 64 && std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-';
  });
}

void check_profile_name(std::string_view name, const std::string& field) {
  if (!is_plain_name(name))
    throw ParamError(field, "a profile name is 1..64 characters of A-Z a-z 0-9 . _ -");
}

PrinterProfile profile_from_json(const json& j, const std::string& at) {
  if (!j.is_object())
    throw ParamError(at,
                     "must be a printer profile object with name, volume_mm, layer_mm, "
                     "speed, post_print_minutes and formats");
  static const std::set<std::string> known{"name",  "description",        "volume_mm", "layer_mm",
                                           "speed", "post_print_minutes", "formats"};
  for (const auto& [key, value] : j.items()) {
    if (known.contains(key)) continue;
    std::string field = at;
    field += ".";
    field += key;
    throw ParamError(field, "unknown profile setting");
  }

  PrinterProfile p;
  const json& name = member(j, at, "name");
  if (!name.is_string()) throw ParamError(at + ".name", "must be a string");
  p.name = name.get<std::string>();
  check_profile_name(p.name, at + ".name");
  if (const auto it = j.find("description"); it != j.end()) {
    if (!it->is_string()) throw ParamError(at + ".description", "must be a string");
    p.description = it->get<std::string>();
  }
  p.volume = volume_from(member(j, at, "volume_mm"), at + ".volume_mm");
  p.layer_choices_mm = layers_from(member(j, at, "layer_mm"), at + ".layer_mm");
  p.speed = speed_from(member(j, at, "speed"), at + ".speed");
  if (const auto it = j.find("post_print_minutes"); it != j.end()) {
    const std::string field = at + ".post_print_minutes";
    if (!it->is_number()) throw ParamError(field, "must be a number of minutes");
    p.post_print_minutes = it->get<double>();
    if (!(p.post_print_minutes >= 0 && p.post_print_minutes <= kMaxPostMinutes))
      throw ParamError(field, "must be in [0, " + json(kMaxPostMinutes).dump() + "] minutes");
  }
  p.formats = formats_from(member(j, at, "formats"), at + ".formats");
  return p;
}

json profile_to_json(const PrinterProfile& p) {
  json formats = json::array();
  for (const OutputFormat f : p.formats) formats.push_back(std::string(output_format_name(f)));
  const std::string unit(speed_unit_name(p.speed.unit));
  json j = {{"name", p.name},
            {"volume_mm", {p.volume.x_mm, p.volume.y_mm, p.volume.z_mm}},
            {"layer_mm", p.layer_choices_mm},
            {"speed", {{unit, {p.speed.slowest, p.speed.nominal, p.speed.fastest}}}},
            {"post_print_minutes", p.post_print_minutes},
            {"formats", formats}};
  if (!p.description.empty()) j["description"] = p.description;
  return j;
}

}  // namespace countershade
