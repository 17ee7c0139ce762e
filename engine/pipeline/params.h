#pragma once
// The job parameters: one schema for the CLI's --params file and the REST API. Every key is
// optional with the defaults below; unknown keys, wrong types and out-of-range values are
// rejected with ParamError naming the key path (e.g. "lighting.spread_deg").
//
// {
//   "height_mm": 100,          final Z height in mm          (exclusive with scale and fit)
//   "scale": 1000,             mm per input unit
//   "fit": false,              the largest size inside the build volume
//   "orient": "keep",          Z up; "y-up": the file's Y is up; "min-height": turn so the
//                              Z height is smallest
//   "rays": 256,               AO directions per vertex, 16 .. 65536 (adaptive: the most)
//   "max_ray_mm": null,        occluders farther than this (mm, printed size) are ignored;
//                              null: no limit
//   "sampling": {"mode": "fixed" | "adaptive", "first_rays": 64, "standard_error": 0.01},
//                              adaptive: first_rays per vertex, then up to rays where their
//                              estimated error is above standard_error (ambient_occlusion.h)
//   "lighting": {"model": "mixed" | "uniform" | "top" | "directional",
//                "direction": [x, y, z], "spread_deg": 30, "top_share": 0.5},
//   "scattering": {"model": "heat" | "laplacian", "radius_mm": 0.5, "iterations": 10,
//                  "thin_light": false},  light through thin parts (heat model)
//   "strength": 1.0,           0 .. 10
//   "amplitude": "optimised", "balanced" or "percentile": what strength 1 means
//                              (counter_shading.h)
//   "occlusion_share": 0.5,    0 .. 1, optimised amplitude only: the share of the occlusion
//                              difference the colour restores; by default 0.5 under the
//                              uniform sky, 1 under every other light (restored_occlusion)
//   "glow_gain": 1.2,          0 .. 4: the convexity glow the print is predicted to show, as a
//                              multiple of the slabs' fit (convexity_glow.h); by default 1.2
//                              under the uniform sky, 1 under every other light
//   "base_color": [0.5, 0.5, 0.5]  or "scan" (the scan's own vertex colours or texture; the
//                              default for a textured input)
//   "printer_model": "z450",   what the part is sized, checked and estimated for: a built-in
//                              profile's name (engine/printers/builtin_profiles.h) or a whole
//                              profile object (printer_profile.h; the server puts a user
//                              profile's in)
//   "layer_mm": 0.102,         one of the printer's layer_choices_mm, its first by default
//   "texture": {"resolution": "texel" | "vertex", "texel_mm": 0.1},  textured input: where
//                              the shading is computed (engine/pipeline/texel_stage.h)
//   "seed": 1
// }

#include <cstdint>
#include <optional>

#include <nlohmann/json_fwd.hpp>

#include "engine/ao/ambient_occlusion.h"
#include "engine/base/color.h"
#include "engine/geometry/print_estimate.h"
#include "engine/geometry/print_size.h"
#include "engine/numerical/scattering.h"
#include "engine/printers/builtin_profiles.h"
#include "engine/printers/printer_profile.h"
#include "engine/shading/counter_shading.h"

namespace countershade {

/// Where a textured run computes its shading: at the scan's vertices, interpolated to the
/// texels, or at shading points texel_mm apart at the printed size (texel_stage.h).
enum class TextureResolution { vertex, texel };

struct TextureOptions {
  /// texel: a texture carries the shading at the resolution the print shows, as it carries
  /// the scan's colour; vertex is the faster choice (the vertices' rays only).
  TextureResolution resolution = TextureResolution::texel;
  double texel_mm = 0.1;  // in [0.02, 10]; never finer than the texture's own texels
};

struct Params {
  std::optional<double> height_mm;
  std::optional<double> scale;
  bool fit = false;
  Orientation orient = Orientation::keep;
  int rays = 256;
  std::optional<double> max_ray_mm;
  /// Absent: every vertex gets `rays`.
  std::optional<AdaptiveSampling> adaptive;
  // Mixed: a print's colour cannot know the light it will be seen in, and colours made for
  // both a uniform sky and light from above serve both (tests/fidelity/README.md).
  Lighting lighting{.model = Lighting::Model::mixed};
  ScatteringOptions scattering;
  double strength = 1.0;
  ShadingAmplitude amplitude = ShadingAmplitude::optimised;
  /// Absent: by the light (default_occlusion_share).
  std::optional<double> occlusion_share;
  /// Absent: by the light (default_glow_gain).
  std::optional<double> glow_gain;
  Color3f base_color{0.5f, 0.5f, 0.5f};
  bool base_color_from_scan = false;
  /// base_color was set (a colour or "scan"); when not, a textured input uses its texture.
  bool base_color_given = false;
  PrinterProfile printer = default_profile();
  double layer_mm = default_profile().layer_choices_mm.front();
  TextureOptions texture;
  std::uint64_t seed = 1;

  /// The sizing, for printer.volume.
  SizeRequest size_request() const;
  AoOptions ao_options() const;
};

/// What the renders of the fidelity benchmark ask for (tests/fidelity/README.md, 2026-12-20):
/// under a uniform sky half the occlusion difference, whose full restoration over-darkens
/// crevices that the print's glow already sets off (contrast within 0.8 to 1.25 in 13 of 24
/// band-cases against 6, E lower on the bunny and the relief in every one); from above and in
/// the mixed default all of it, where the same renders show no gain from less.
double default_occlusion_share(Lighting::Model model);
/// params.occlusion_share, or the light's default.
double occlusion_share(const Params& params);

/// What the renders ask of the glow (tests/fidelity/README.md, 2026-12-25): under a uniform sky
/// real meshes glow more than the corrugated slabs the model was fitted on (why is not measured;
/// a bump lit from every side, where a slab's ridge is lit along one axis, is one guess). Colours
/// that correct 1.2 times the fit bring the bunny, the relief and Suzanne within the contrast
/// band in 78 of 81 band-cases against 62, harming none (1.25 overshoots the relief's coarse
/// bands). From above, and so in the mixed default, the fit itself: the slabs' gain is nearly
/// the same under both lights, and from above the named-light colours meet the band everywhere.
double default_glow_gain(Lighting::Model model);
/// params.glow_gain, or the light's default.
double glow_gain(const Params& params);

/// Parses and validates; throws ParamError naming the key.
Params params_from_json(const nlohmann::json& json);
/// Every key, as applied (defaults filled in).
nlohmann::json params_to_json(const Params& params);
/// Checks ranges and exclusivity of an already built Params (the CLI builds one from flags).
void validate(const Params& params);

}  // namespace countershade
