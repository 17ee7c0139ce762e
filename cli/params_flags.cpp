#include "cli/params_flags.h"

#include <filesystem>
#include <fstream>
#include <string>

#include "engine/base/errors.h"
#include "engine/printers/builtin_profiles.h"

namespace countershade::cli {
namespace {

using nlohmann::json;

json read_params_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError(path + ": cannot open the parameters file");
  try {
    return json::parse(in);
  } catch (const json::parse_error& e) {
    throw ParamError("params",
                     path + ": not valid JSON at byte " + std::to_string(e.byte) + ": " + e.what());
  } catch (const json::exception& e) {
    // Not only parse_error: a number beyond double's range ("1e999") is out_of_range 406
    // (found by tests/fuzz/fuzz_params).
    throw ParamError("params", path + ": not valid JSON: " + e.what());
  }
}

/// --printer-model NAME (a built-in profile) or FILE.json (a profile of one's own).
json printer_model_json(const std::string& value) {
  if (std::filesystem::path(value).extension() == ".json") return read_params_file(value);
  return value;
}

}  // namespace

PrinterProfile printer_model_from(Arguments& a) {
  const auto value = a.value("--printer-model");
  if (!value) return default_profile();
  const json model = printer_model_json(*value);
  if (model.is_string()) return builtin_profile(model.get<std::string>(), "--printer-model");
  return profile_from_json(model, "--printer-model");
}

/// A sizing flag replaces any sizing j had, since the three are exclusive.
void sizing_json_from(Arguments& a, json& j) {
  const auto height = a.value("--height-mm");
  const auto scale = a.value("--scale");
  const bool fit = a.flag("--fit");
  if (int(height.has_value()) + int(scale.has_value()) + int(fit) > 1)
    throw UsageError("--height-mm, --scale and --fit are mutually exclusive");
  if (height || scale || fit) {
    j.erase("height_mm");
    j.erase("scale");
    j.erase("fit");
  }
  if (height) j["height_mm"] = Arguments::to_number(*height, "--height-mm");
  if (scale) j["scale"] = Arguments::to_number(*scale, "--scale");
  if (fit) j["fit"] = true;
  if (auto v = a.value("--orient")) j["orient"] = *v;
  if (auto v = a.value("--layer-mm")) j["layer_mm"] = Arguments::to_number(*v, "--layer-mm");
  if (auto v = a.value("--printer-model")) j["printer_model"] = printer_model_json(*v);
}

/// Command-line flags override the --params file, key by key.
json params_json_from(Arguments& a) {
  json j = json::object();
  if (auto file = a.value("--params")) j = read_params_file(*file);
  if (!j.is_object()) throw ParamError("params", "the parameters file must hold a JSON object");
  sizing_json_from(a, j);
  if (auto v = a.value("--rays")) j["rays"] = Arguments::to_integer(*v, "--rays");
  if (auto v = a.value("--max-ray-mm")) j["max_ray_mm"] = Arguments::to_number(*v, "--max-ray-mm");
  if (auto v = a.value("--sampling")) j["sampling"]["mode"] = *v;
  if (auto v = a.value("--first-rays"))
    j["sampling"]["first_rays"] = Arguments::to_integer(*v, "--first-rays");
  if (auto v = a.value("--ray-error"))
    j["sampling"]["standard_error"] = Arguments::to_number(*v, "--ray-error");
  if (auto v = a.value("--lighting")) j["lighting"]["model"] = *v;
  if (auto v = a.value("--light-dir")) {
    const Vec3f d = Arguments::to_vector(*v, "--light-dir");
    j["lighting"]["direction"] = {d.x, d.y, d.z};
  }
  if (auto v = a.value("--spread-deg"))
    j["lighting"]["spread_deg"] = Arguments::to_number(*v, "--spread-deg");
  if (auto v = a.value("--top-share"))
    j["lighting"]["top_share"] = Arguments::to_number(*v, "--top-share");
  if (auto v = a.value("--sss")) j["scattering"]["model"] = *v;
  if (auto v = a.value("--radius-mm"))
    j["scattering"]["radius_mm"] = Arguments::to_number(*v, "--radius-mm");
  if (auto v = a.value("--iterations"))
    j["scattering"]["iterations"] = Arguments::to_integer(*v, "--iterations");
  if (auto v = a.value("--thin-light")) {
    if (*v != "on" && *v != "off") throw UsageError("--thin-light must be on or off");
    j["scattering"]["thin_light"] = *v == "on";
  }
  if (auto v = a.value("--strength")) j["strength"] = Arguments::to_number(*v, "--strength");
  if (auto v = a.value("--amplitude")) j["amplitude"] = *v;
  if (auto v = a.value("--occlusion-share"))
    j["occlusion_share"] = Arguments::to_number(*v, "--occlusion-share");
  if (auto v = a.value("--glow-gain")) j["glow_gain"] = Arguments::to_number(*v, "--glow-gain");
  if (auto v = a.value("--base-color")) {
    if (*v == "scan") {
      j["base_color"] = "scan";
    } else {
      const Color3f c = Arguments::to_color(*v, "--base-color");
      j["base_color"] = {c.r, c.g, c.b};
    }
  }
  if (auto v = a.value("--texture-resolution")) j["texture"]["resolution"] = *v;
  if (auto v = a.value("--texel-mm"))
    j["texture"]["texel_mm"] = Arguments::to_number(*v, "--texel-mm");
  if (auto v = a.value("--seed")) j["seed"] = Arguments::to_integer(*v, "--seed");
  return j;
}

}  // namespace countershade::cli
