#include "engine/printers/builtin_profiles.h"

#include <array>

#include <nlohmann/json.hpp>

#include "engine/base/errors.h"

namespace countershade {
namespace {

using Unit = PrintSpeed::Unit;

// Each figure as deploy/printers.md cites it (document, maker); where a maker quotes one speed,
// slowest, nominal and fastest are that one figure, and a quoted range's nominal is its middle.
// A function's static, so that other statics may use the profiles whatever the order of
// initialisation.
const std::array<PrinterProfile, 4>& profiles() {
  static const std::array<PrinterProfile, 4> kProfiles{{
      // The paper's printer (section 4): 2 to 4 layers a minute, nominal 3.3, so that a 10 mm
      // part at 0.102 mm is about 30 minutes; 90 minutes' drying before depowdering.
      {.name = "z450",
       .description = "ZCorp ZPrinter 450",
       .volume = {203.0, 254.0, 204.0},
       .layer_choices_mm = {0.102, 0.089},
       .speed = {Unit::layers_per_minute, 2.0, 3.3, 4.0},
       .post_print_minutes = 90.0,
       .formats = {OutputFormat::vrml, OutputFormat::ply}},
      // The Z450's line today (3D Systems bought Z Corporation): one quoted vertical speed.
      {.name = "projet-cjp-660pro",
       .description = "3D Systems ProJet CJP 660Pro",
       .volume = {254.0, 381.0, 203.0},
       .layer_choices_mm = {0.1},
       .speed = {Unit::mm_per_hour, 28.0, 28.0, 28.0},
       .post_print_minutes = 0.0,
       .formats = {OutputFormat::vrml, OutputFormat::ply}},
      // The large bed of the same line: the speed is quoted as a range.
      {.name = "projet-cjp-860pro",
       .description = "3D Systems ProJet CJP 860Pro",
       .volume = {508.0, 381.0, 229.0},
       .layer_choices_mm = {0.1},
       .speed = {Unit::mm_per_hour, 5.0, 10.0, 15.0},
       .post_print_minutes = 0.0,
       .formats = {OutputFormat::vrml, OutputFormat::ply}},
      // Multi Jet Fusion in colour. HP quotes a build speed in cm3/h over the whole bed:
      // 1817 cm3/h / (33.2 cm x 19.0 cm) = 2.88 cm/h of height.
      {.name = "hp-jet-fusion-580",
       .description = "HP Jet Fusion 580 Color",
       .volume = {332.0, 190.0, 248.0},
       .layer_choices_mm = {0.08},
       .speed = {Unit::mm_per_hour, 28.8, 28.8, 28.8},
       .post_print_minutes = 0.0,
       .formats = {OutputFormat::threemf, OutputFormat::obj, OutputFormat::vrml}},
  }};
  return kProfiles;
}

}  // namespace

std::span<const PrinterProfile> builtin_profiles() {
  return profiles();
}

const PrinterProfile& default_profile() {
  return profiles().front();
}

const PrinterProfile* find_builtin_profile(std::string_view name) {
  for (const PrinterProfile& p : profiles())
    if (p.name == name) return &p;
  return nullptr;
}

const PrinterProfile& builtin_profile(std::string_view name, const std::string& field) {
  if (const PrinterProfile* p = find_builtin_profile(name)) return *p;
  throw ParamError(field, "unknown printer model '" + std::string(name) +
                              "' (known: " + builtin_profile_names() + ")");
}

nlohmann::json printer_model_param(const PrinterProfile& profile) {
  const PrinterProfile* builtin = find_builtin_profile(profile.name);
  if (builtin != nullptr && *builtin == profile) return profile.name;
  return profile_to_json(profile);
}

std::string builtin_profile_names() {
  std::string names;
  for (const PrinterProfile& p : profiles()) names += (names.empty() ? "" : ", ") + p.name;
  return names;
}

}  // namespace countershade
