#include "engine/pipeline/params.h"

#include <cmath>
#include <initializer_list>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "engine/base/errors.h"

namespace countershade {
namespace {

using nlohmann::json;

// Limits that keep a job meaningful and bounded; each names its unit.
constexpr double kMaxHeightMm = 1000.0;
constexpr int kMinRays = 16, kMaxRays = 65536;
// Finer than 0.02 mm is four times the Z450's finest dot pitch; coarser than 10 mm is no
// finer than a scan's vertices.
constexpr double kMinTexelMm = 0.02, kMaxTexelMm = 10.0;
constexpr double kMaxSpreadDeg = 90.0;
constexpr double kMaxRadiusMm = 50.0;
constexpr int kMaxIterations = 100000;
constexpr double kMaxStrength = 10.0;
// Four times the slabs' fit is past anything a render has asked for (1.25 at most).
constexpr double kMaxGlowGain = 4.0;
constexpr double kMaxRayMm = 10000.0;

std::string path_of(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

void reject_unknown_keys(const json& object, const std::string& parent,
                         std::initializer_list<const char*> known) {
  const std::set<std::string> allowed(known.begin(), known.end());
  for (const auto& [key, value] : object.items()) {
    // An empty key would make an empty key path, which names nothing (found by tests/fuzz).
    if (key.empty()) {
      throw ParamError(parent.empty() ? "params" : parent, "has an empty key \"\"");
    }
    if (!allowed.contains(key)) throw ParamError(path_of(parent, key), "unknown parameter");
  }
}

double number_in(const json& value, const std::string& key, double lo, double hi,
                 bool lo_inclusive = true) {
  if (!value.is_number()) throw ParamError(key, "must be a number");
  const double x = value.get<double>();
  const bool above = lo_inclusive ? x >= lo : x > lo;
  if (!std::isfinite(x) || !above || x > hi) {
    throw ParamError(key, "must be " + std::string(lo_inclusive ? "in [" : "in (") +
                              json(lo).dump() + ", " + json(hi).dump() + "], got " + value.dump());
  }
  return x;
}

long long integer_in(const json& value, const std::string& key, long long lo, long long hi) {
  if (!value.is_number_integer() && !value.is_number_unsigned())
    throw ParamError(key, "must be an integer");
  if (value.is_number_unsigned() &&
      value.get<unsigned long long>() > static_cast<unsigned long long>(hi))
    throw ParamError(key, "must be at most " + std::to_string(hi));
  const long long x = value.get<long long>();
  if (x < lo || x > hi)
    throw ParamError(key, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return x;
}

std::string choice(const json& value, const std::string& key,
                   std::initializer_list<const char*> options) {
  std::string all;
  for (const char* o : options) all += std::string(all.empty() ? "" : ", ") + o;
  if (!value.is_string()) throw ParamError(key, "must be one of " + all);
  auto text = value.get<std::string>();
  for (const char* o : options)
    if (text == o) return text;
  throw ParamError(key, "must be one of " + all + ", got \"" + text + "\"");
}

const json& object(const json& value, const std::string& key) {
  if (!value.is_object()) throw ParamError(key, "must be an object");
  return value;
}

Vec3f direction_from(const json& value, const std::string& key) {
  if (!value.is_array() || value.size() != 3)
    throw ParamError(key, "must be an array of 3 numbers");
  Vec3f d;
  for (int i = 0; i < 3; ++i) d[i] = static_cast<float>(number_in(value[i], key, -1e6, 1e6));
  if (norm(d) < 1e-12f) throw ParamError(key, "must not be the zero vector");
  return normalized(d);
}

Color3f color_from(const json& value, const std::string& key) {
  if (!value.is_array() || value.size() != 3)
    throw ParamError(key, "must be [r, g, b] with channels in [0, 1], or \"scan\"");
  return {static_cast<float>(number_in(value[0], key, 0, 1)),
          static_cast<float>(number_in(value[1], key, 0, 1)),
          static_cast<float>(number_in(value[2], key, 0, 1))};
}

void parse_lighting(const json& j, Lighting& lighting) {
  object(j, "lighting");
  reject_unknown_keys(j, "lighting", {"model", "direction", "spread_deg", "top_share"});
  if (j.contains("model")) {
    const auto m = choice(j["model"], "lighting.model", {"uniform", "top", "mixed", "directional"});
    lighting.model = m == "uniform" ? Lighting::Model::uniform
                     : m == "top"   ? Lighting::Model::top
                     : m == "mixed" ? Lighting::Model::mixed
                                    : Lighting::Model::directional;
  }
  if (j.contains("top_share"))
    lighting.top_share = number_in(j["top_share"], "lighting.top_share", 0, 1);
  if (j.contains("direction"))
    lighting.direction = direction_from(j["direction"], "lighting.direction");
  if (j.contains("spread_deg"))
    lighting.spread_deg =
        number_in(j["spread_deg"], "lighting.spread_deg", 0, kMaxSpreadDeg, false);
}

void parse_scattering(const json& j, ScatteringOptions& scattering) {
  object(j, "scattering");
  reject_unknown_keys(j, "scattering", {"model", "radius_mm", "iterations", "thin_light"});
  if (j.contains("model")) {
    scattering.model = choice(j["model"], "scattering.model", {"heat", "laplacian"}) == "heat"
                           ? ScatteringOptions::Model::heat
                           : ScatteringOptions::Model::laplacian;
  }
  if (j.contains("radius_mm"))
    scattering.radius_mm = number_in(j["radius_mm"], "scattering.radius_mm", 0, kMaxRadiusMm);
  if (j.contains("iterations"))
    scattering.iterations =
        static_cast<int>(integer_in(j["iterations"], "scattering.iterations", 0, kMaxIterations));
  if (j.contains("thin_light")) {
    if (!j["thin_light"].is_boolean())
      throw ParamError("scattering.thin_light", "must be true or false");
    scattering.thin_light = j["thin_light"].get<bool>();
  }
}

void parse_texture(const json& j, TextureOptions& texture) {
  object(j, "texture");
  reject_unknown_keys(j, "texture", {"resolution", "texel_mm"});
  if (j.contains("resolution"))
    texture.resolution =
        choice(j["resolution"], "texture.resolution", {"texel", "vertex"}) == "texel"
            ? TextureResolution::texel
            : TextureResolution::vertex;
  if (j.contains("texel_mm"))
    texture.texel_mm = number_in(j["texel_mm"], "texture.texel_mm", kMinTexelMm, kMaxTexelMm);
}

void parse_sampling(const json& j, std::optional<AdaptiveSampling>& adaptive) {
  object(j, "sampling");
  reject_unknown_keys(j, "sampling", {"mode", "first_rays", "standard_error"});
  const bool is_adaptive =
      j.contains("mode") && choice(j["mode"], "sampling.mode", {"fixed", "adaptive"}) == "adaptive";
  if (!is_adaptive) {
    for (const char* key : {"first_rays", "standard_error"})
      if (j.contains(key))
        throw ParamError(std::string("sampling.") + key, "only with sampling.mode adaptive");
    adaptive.reset();
    return;
  }
  AdaptiveSampling a;
  if (j.contains("first_rays"))
    a.first_rays =
        static_cast<int>(integer_in(j["first_rays"], "sampling.first_rays", kMinRays, kMaxRays));
  if (j.contains("standard_error"))
    a.standard_error = number_in(j["standard_error"], "sampling.standard_error", 0, 1, false);
  adaptive = a;
}

// "must be 0.102 or 0.089 (the ZCorp ZPrinter 450's layer thicknesses)"
std::string layer_choices_message(const PrinterProfile& printer) {
  return "must be " + printer.layer_choices_text() + " (the " +
         (printer.description.empty() ? printer.name : printer.description) +
         "'s layer thicknesses)";
}

PrinterProfile printer_from(const json& value) {
  if (value.is_string()) return builtin_profile(value.get<std::string>(), "printer_model");
  if (value.is_object()) return profile_from_json(value, "printer_model");
  throw ParamError("printer_model", "must be a printer model's name (" + builtin_profile_names() +
                                        ") or a printer profile object");
}

}  // namespace

SizeRequest Params::size_request() const {
  SizeRequest r;
  r.height_mm = height_mm;
  r.scale = scale;
  r.fit = fit;
  r.orient = orient;
  return r;
}

AoOptions Params::ao_options() const {
  AoOptions o;
  o.rays = rays;
  o.lighting = lighting;
  o.seed = seed;
  if (max_ray_mm) o.max_distance = *max_ray_mm;
  o.adaptive = adaptive;
  return o;
}

void validate(const Params& p) {
  const int sizing = int(p.height_mm.has_value()) + int(p.scale.has_value()) + int(p.fit);
  if (sizing > 1)
    throw ParamError(p.fit ? "fit" : "scale", "height_mm, scale and fit are mutually exclusive");
  if (p.height_mm && !(*p.height_mm > 0 && *p.height_mm <= kMaxHeightMm))
    throw ParamError("height_mm", "must be in (0, " + json(kMaxHeightMm).dump() + "] mm");
  if (p.scale && !(std::isfinite(*p.scale) && *p.scale > 0))
    throw ParamError("scale", "must be a positive number (mm per input unit)");
  if (!(p.texture.texel_mm >= kMinTexelMm && p.texture.texel_mm <= kMaxTexelMm))
    throw ParamError("texture.texel_mm", "must be in [0.02, 10] mm");
  if (p.rays < kMinRays || p.rays > kMaxRays)
    throw ParamError(
        "rays", "must be in [" + std::to_string(kMinRays) + ", " + std::to_string(kMaxRays) + "]");
  if (p.max_ray_mm && !(*p.max_ray_mm > 0 && *p.max_ray_mm <= kMaxRayMm))
    throw ParamError("max_ray_mm", "must be in (0, 10000] mm");
  if (p.adaptive && p.adaptive->first_rays > p.rays)
    throw ParamError("sampling.first_rays", "must be at most rays (" + std::to_string(p.rays) +
                                                "), the most a vertex gets");
  if (p.adaptive && !(p.adaptive->standard_error > 0 && p.adaptive->standard_error <= 1))
    throw ParamError("sampling.standard_error", "must be in (0, 1]");
  if (!(p.lighting.spread_deg > 0 && p.lighting.spread_deg <= kMaxSpreadDeg))
    throw ParamError("lighting.spread_deg", "must be in (0, 90] degrees");
  if (!is_finite(p.lighting.direction) || norm(p.lighting.direction) < 1e-12f)
    throw ParamError("lighting.direction", "must be a non-zero finite vector");
  if (!(p.scattering.radius_mm >= 0 && p.scattering.radius_mm <= kMaxRadiusMm))
    throw ParamError("scattering.radius_mm", "must be in [0, 50] mm");
  if (p.scattering.iterations < 0 || p.scattering.iterations > kMaxIterations)
    throw ParamError("scattering.iterations", "must be in [0, 100000]");
  if (!(p.strength >= 0 && p.strength <= kMaxStrength))
    throw ParamError("strength", "must be in [0, 10]");
  for (float c : {p.base_color.r, p.base_color.g, p.base_color.b})
    if (!(c >= 0 && c <= 1)) throw ParamError("base_color", "channels must be in [0, 1]");
  if (!p.printer.prints_layer(p.layer_mm))
    throw ParamError("layer_mm", layer_choices_message(p.printer));
}

double default_occlusion_share(Lighting::Model model) {
  return model == Lighting::Model::uniform ? 0.5 : 1.0;
}

double occlusion_share(const Params& params) {
  return params.occlusion_share.value_or(default_occlusion_share(params.lighting.model));
}

double default_glow_gain(Lighting::Model model) {
  return model == Lighting::Model::uniform ? 1.2 : 1.0;
}

double glow_gain(const Params& params) {
  return params.glow_gain.value_or(default_glow_gain(params.lighting.model));
}

Params params_from_json(const json& j) {
  if (!j.is_object()) throw ParamError("params", "must be a JSON object");
  reject_unknown_keys(j, "",
                      {"height_mm", "scale", "fit", "orient", "rays", "max_ray_mm", "sampling",
                       "lighting", "scattering", "strength", "amplitude", "occlusion_share",
                       "glow_gain", "base_color", "printer_model", "layer_mm", "texture", "seed"});
  Params p;
  if (j.contains("height_mm") && !j["height_mm"].is_null())
    p.height_mm = number_in(j["height_mm"], "height_mm", 0, kMaxHeightMm, false);
  if (j.contains("scale") && !j["scale"].is_null())
    p.scale = number_in(j["scale"], "scale", 0, 1e9, false);
  if (j.contains("fit")) {
    if (!j["fit"].is_boolean()) throw ParamError("fit", "must be true or false");
    p.fit = j["fit"].get<bool>();
  }
  if (j.contains("orient")) {
    const std::string orient = choice(j["orient"], "orient", {"keep", "y-up", "min-height"});
    p.orient = orient == "keep"   ? Orientation::keep
               : orient == "y-up" ? Orientation::y_up
                                  : Orientation::min_height;
  }
  if (j.contains("rays"))
    p.rays = static_cast<int>(integer_in(j["rays"], "rays", kMinRays, kMaxRays));
  if (j.contains("max_ray_mm") && !j["max_ray_mm"].is_null())
    p.max_ray_mm = number_in(j["max_ray_mm"], "max_ray_mm", 0, kMaxRayMm, false);
  if (j.contains("sampling")) parse_sampling(j["sampling"], p.adaptive);
  if (j.contains("lighting")) parse_lighting(j["lighting"], p.lighting);
  if (j.contains("scattering")) parse_scattering(j["scattering"], p.scattering);
  if (j.contains("strength")) p.strength = number_in(j["strength"], "strength", 0, kMaxStrength);
  if (j.contains("amplitude"))
    p.amplitude = shading_amplitude_from_string(
        choice(j["amplitude"], "amplitude", {"optimised", "balanced", "percentile"}));
  if (j.contains("occlusion_share") && !j["occlusion_share"].is_null())
    p.occlusion_share = number_in(j["occlusion_share"], "occlusion_share", 0, 1);
  if (j.contains("glow_gain") && !j["glow_gain"].is_null())
    p.glow_gain = number_in(j["glow_gain"], "glow_gain", 0, kMaxGlowGain);
  if (j.contains("base_color")) {
    p.base_color_given = true;
    const auto& c = j["base_color"];
    if (c.is_string() && c.get<std::string>() == "scan") {
      p.base_color_from_scan = true;
    } else {
      p.base_color = color_from(c, "base_color");
    }
  }
  if (j.contains("printer_model")) p.printer = printer_from(j["printer_model"]);
  p.layer_mm = j.contains("layer_mm") ? number_in(j["layer_mm"], "layer_mm", 0, 10, false)
                                      : p.printer.layer_choices_mm.front();
  if (j.contains("texture")) parse_texture(j["texture"], p.texture);
  if (j.contains("seed"))
    p.seed = static_cast<std::uint64_t>(integer_in(j["seed"], "seed", 0, 9007199254740991LL));
  validate(p);
  return p;
}

json params_to_json(const Params& p) {
  json j;
  j["height_mm"] = p.height_mm ? json(*p.height_mm) : json(nullptr);
  j["scale"] = p.scale ? json(*p.scale) : json(nullptr);
  j["fit"] = p.fit;
  j["orient"] = p.orient == Orientation::keep   ? "keep"
                : p.orient == Orientation::y_up ? "y-up"
                                                : "min-height";
  j["rays"] = p.rays;
  j["max_ray_mm"] = p.max_ray_mm ? json(*p.max_ray_mm) : json(nullptr);
  j["sampling"] = p.adaptive ? json{{"mode", "adaptive"},
                                    {"first_rays", p.adaptive->first_rays},
                                    {"standard_error", p.adaptive->standard_error}}
                             : json{{"mode", "fixed"}};
  const char* model = p.lighting.model == Lighting::Model::uniform ? "uniform"
                      : p.lighting.model == Lighting::Model::top   ? "top"
                      : p.lighting.model == Lighting::Model::mixed ? "mixed"
                                                                   : "directional";
  j["lighting"] = {
      {"model", model},
      {"direction", {p.lighting.direction.x, p.lighting.direction.y, p.lighting.direction.z}},
      {"spread_deg", p.lighting.spread_deg},
      {"top_share", p.lighting.top_share}};
  j["scattering"] = {
      {"model", p.scattering.model == ScatteringOptions::Model::heat ? "heat" : "laplacian"},
      {"radius_mm", p.scattering.radius_mm},
      {"iterations", p.scattering.iterations},
      {"thin_light", p.scattering.thin_light}};
  j["strength"] = p.strength;
  j["amplitude"] = shading_amplitude_name(p.amplitude);
  j["occlusion_share"] = occlusion_share(p);
  j["glow_gain"] = glow_gain(p);
  j["base_color"] = p.base_color_from_scan
                        ? json("scan")
                        : json::array({p.base_color.r, p.base_color.g, p.base_color.b});
  j["printer_model"] = printer_model_param(p.printer);
  j["layer_mm"] = p.layer_mm;
  j["texture"] = {
      {"resolution", p.texture.resolution == TextureResolution::texel ? "texel" : "vertex"},
      {"texel_mm", p.texture.texel_mm}};
  j["seed"] = p.seed;
  return j;
}

}  // namespace countershade
