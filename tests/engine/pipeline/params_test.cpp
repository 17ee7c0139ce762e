// The job parameter schema: defaults, round trip, and errors that name the key.
#include <gtest/gtest.h>

#include <limits>

#include <nlohmann/json.hpp>

#include "engine/base/errors.h"
#include "engine/pipeline/params.h"

namespace countershade {
namespace {

using nlohmann::json;

std::string rejected_key(const json& j) {
  try {
    params_from_json(j);
  } catch (const ParamError& e) {
    return e.key();
  }
  return "(accepted)";
}

TEST(Params, EmptyObjectGivesDocumentedDefaults) {
  const Params p = params_from_json(json::object());
  EXPECT_FALSE(p.height_mm);
  EXPECT_FALSE(p.scale);
  EXPECT_FALSE(p.fit);
  EXPECT_EQ(p.rays, 256);
  EXPECT_EQ(p.lighting.model, Lighting::Model::mixed);
  EXPECT_DOUBLE_EQ(p.lighting.top_share, 0.5);
  EXPECT_EQ(p.scattering.model, ScatteringOptions::Model::heat);
  EXPECT_DOUBLE_EQ(p.strength, 1.0);
  EXPECT_EQ(p.amplitude, ShadingAmplitude::optimised);
  EXPECT_EQ(p.base_color, (Color3f{0.5f, 0.5f, 0.5f}));
  EXPECT_DOUBLE_EQ(p.layer_mm, 0.102);
  EXPECT_EQ(p.seed, 1u);
  EXPECT_EQ(p.size_request().default_height_mm, 100.0);
}

TEST(Params, RoundTripsThroughJson) {
  const json in = {
      {"height_mm", 80},
      {"orient", "min-height"},
      {"rays", 64},
      {"lighting", {{"model", "directional"}, {"direction", {0, 0, 2}}, {"spread_deg", 10}}},
      {"scattering", {{"model", "laplacian"}, {"iterations", 7}, {"thin_light", true}}},
      {"strength", 2.5},
      {"amplitude", "balanced"},
      {"base_color", {0.8, 0.6, 0.4}},
      {"layer_mm", 0.089},
      {"seed", 42}};
  const Params p = params_from_json(in);
  EXPECT_EQ(*p.height_mm, 80.0);
  EXPECT_EQ(p.orient, Orientation::min_height);
  EXPECT_EQ(p.lighting.direction, (Vec3f{0, 0, 1}));  // normalised
  EXPECT_EQ(p.scattering.iterations, 7);
  EXPECT_TRUE(p.scattering.thin_light);
  EXPECT_FALSE(Params{}.scattering.thin_light);
  EXPECT_THROW(params_from_json({{"scattering", {{"thin_light", 1}}}}), ParamError);
  const json out = params_to_json(p);
  const Params again = params_from_json(out);
  EXPECT_EQ(params_to_json(again), out);
  EXPECT_EQ(out["lighting"]["model"], "directional");
  EXPECT_EQ(out["scattering"]["model"], "laplacian");
  EXPECT_EQ(p.amplitude, ShadingAmplitude::balanced);
  EXPECT_EQ(out["amplitude"], "balanced");
  EXPECT_EQ(out["height_mm"], 80.0);
  EXPECT_TRUE(out["scale"].is_null());
}

TEST(Params, MixedLightingAndItsShareRoundTrip) {
  const Params p = params_from_json({{"lighting", {{"model", "mixed"}, {"top_share", 0.25}}}});
  EXPECT_EQ(p.lighting.model, Lighting::Model::mixed);
  EXPECT_DOUBLE_EQ(p.lighting.top_share, 0.25);
  const json out = params_to_json(p);
  EXPECT_EQ(out["lighting"]["model"], "mixed");
  EXPECT_DOUBLE_EQ(out["lighting"]["top_share"].get<double>(), 0.25);
  EXPECT_EQ(params_to_json(params_from_json(out)), out);
  EXPECT_EQ(rejected_key({{"lighting", {{"top_share", 1.2}}}}), "lighting.top_share");
  EXPECT_EQ(rejected_key({{"lighting", {{"top_share", "half"}}}}), "lighting.top_share");
}

TEST(Params, EveryOrientationRoundTrips) {
  const std::pair<const char*, Orientation> names[] = {{"keep", Orientation::keep},
                                                       {"y-up", Orientation::y_up},
                                                       {"min-height", Orientation::min_height}};
  for (const auto& [name, orient] : names) {
    const Params p = params_from_json({{"orient", name}});
    EXPECT_EQ(p.orient, orient) << name;
    EXPECT_EQ(params_to_json(p)["orient"], name);
  }
  EXPECT_EQ(rejected_key({{"orient", "z-up"}}), "orient");
}

TEST(Params, ScanBaseColourIsAKeyword) {
  EXPECT_TRUE(params_from_json({{"base_color", "scan"}}).base_color_from_scan);
  EXPECT_EQ(rejected_key({{"base_color", "red"}}), "base_color");
}

TEST(Params, TextureResolutionAndTexelSizeRoundTrip) {
  const Params defaults = params_from_json(json::object());
  EXPECT_EQ(defaults.texture.resolution, TextureResolution::texel);
  EXPECT_DOUBLE_EQ(defaults.texture.texel_mm, 0.1);
  const Params p = params_from_json({{"texture", {{"resolution", "vertex"}, {"texel_mm", 0.25}}}});
  EXPECT_EQ(p.texture.resolution, TextureResolution::vertex);
  EXPECT_DOUBLE_EQ(p.texture.texel_mm, 0.25);
  const Params again = params_from_json(params_to_json(p));
  EXPECT_EQ(again.texture.resolution, TextureResolution::vertex);
  EXPECT_DOUBLE_EQ(again.texture.texel_mm, 0.25);
  EXPECT_EQ(rejected_key({{"texture", {{"resolution", "pixel"}}}}), "texture.resolution");
  EXPECT_EQ(rejected_key({{"texture", {{"texel_mm", 0.001}}}}), "texture.texel_mm");
  EXPECT_EQ(rejected_key({{"texture", {{"size", 1}}}}), "texture.size");
}

TEST(Params, ShortRaysAndAdaptiveSamplingRoundTrip) {
  const Params defaults = params_from_json(json::object());
  EXPECT_FALSE(defaults.max_ray_mm);
  EXPECT_FALSE(defaults.adaptive);
  EXPECT_EQ(defaults.ao_options().max_distance, std::numeric_limits<double>::infinity());
  const Params p = params_from_json(
      {{"rays", 1024},
       {"max_ray_mm", 5},
       {"sampling", {{"mode", "adaptive"}, {"first_rays", 32}, {"standard_error", 0.02}}}});
  ASSERT_TRUE(p.max_ray_mm && p.adaptive);
  EXPECT_DOUBLE_EQ(*p.max_ray_mm, 5.0);
  EXPECT_EQ(p.adaptive->first_rays, 32);
  EXPECT_DOUBLE_EQ(p.adaptive->standard_error, 0.02);
  const AoOptions o = p.ao_options();
  EXPECT_DOUBLE_EQ(o.max_distance, 5.0);
  ASSERT_TRUE(o.adaptive);
  EXPECT_EQ(o.adaptive->first_rays, 32);
  EXPECT_EQ(o.rays, 1024);
  const Params again = params_from_json(params_to_json(p));
  EXPECT_EQ(params_to_json(again), params_to_json(p));
  // Adaptive by itself takes the defaults; fixed says so.
  const Params plain = params_from_json({{"sampling", {{"mode", "adaptive"}}}});
  EXPECT_EQ(plain.adaptive->first_rays, 64);
  EXPECT_DOUBLE_EQ(plain.adaptive->standard_error, 0.01);
  EXPECT_EQ(params_to_json(defaults)["sampling"], json({{"mode", "fixed"}}));
  EXPECT_TRUE(params_to_json(defaults)["max_ray_mm"].is_null());

  EXPECT_EQ(rejected_key({{"max_ray_mm", 0}}), "max_ray_mm");
  EXPECT_EQ(rejected_key({{"max_ray_mm", "far"}}), "max_ray_mm");
  EXPECT_EQ(rejected_key({{"sampling", {{"mode", "clever"}}}}), "sampling.mode");
  EXPECT_EQ(rejected_key({{"sampling", {{"first_rays", 32}}}}), "sampling.first_rays");
  EXPECT_EQ(rejected_key({{"sampling", {{"mode", "adaptive"}, {"first_rays", 512}}}}),
            "sampling.first_rays");  // above rays (256)
  EXPECT_EQ(rejected_key({{"sampling", {{"mode", "adaptive"}, {"standard_error", 0}}}}),
            "sampling.standard_error");
  EXPECT_EQ(rejected_key({{"sampling", {{"mode", "adaptive"}, {"guess", 1}}}}), "sampling.guess");
}

TEST(Params, ErrorsNameTheKey) {
  EXPECT_EQ(rejected_key({{"colour", 1}}), "colour");
  EXPECT_EQ(rejected_key({{"lighting", {{"modle", "top"}}}}), "lighting.modle");
  EXPECT_EQ(rejected_key({{"rays", 8}}), "rays");
  EXPECT_EQ(rejected_key({{"rays", 100000}}), "rays");
  EXPECT_EQ(rejected_key({{"rays", 64.5}}), "rays");
  EXPECT_EQ(rejected_key({{"height_mm", -3}}), "height_mm");
  EXPECT_EQ(rejected_key({{"height_mm", "tall"}}), "height_mm");
  EXPECT_EQ(rejected_key({{"lighting", {{"spread_deg", 0}}}}), "lighting.spread_deg");
  EXPECT_EQ(rejected_key({{"lighting", {{"direction", {0, 0, 0}}}}}), "lighting.direction");
  EXPECT_EQ(rejected_key({{"lighting", {{"model", "sunny"}}}}), "lighting.model");
  EXPECT_EQ(rejected_key({{"scattering", {{"radius_mm", -1}}}}), "scattering.radius_mm");
  EXPECT_EQ(rejected_key({{"scattering", 3}}), "scattering");
  EXPECT_EQ(rejected_key({{"strength", 11}}), "strength");
  EXPECT_EQ(rejected_key({{"amplitude", "physical"}}), "amplitude");
  EXPECT_EQ(rejected_key({{"amplitude", 1}}), "amplitude");
  EXPECT_EQ(rejected_key({{"occlusion_share", 1.5}}), "occlusion_share");
  EXPECT_EQ(rejected_key({{"occlusion_share", -0.1}}), "occlusion_share");
  EXPECT_EQ(rejected_key({{"occlusion_share", "half"}}), "occlusion_share");
  EXPECT_EQ(rejected_key({{"glow_gain", -0.5}}), "glow_gain");
  EXPECT_EQ(rejected_key({{"glow_gain", 4.5}}), "glow_gain");
  EXPECT_EQ(rejected_key({{"glow_gain", "strong"}}), "glow_gain");
  EXPECT_EQ(rejected_key({{"base_color", {1, 2, 0}}}), "base_color");
  EXPECT_EQ(rejected_key({{"layer_mm", 0.2}}), "layer_mm");
  EXPECT_EQ(rejected_key({{"seed", -1}}), "seed");
  EXPECT_EQ(rejected_key({{"fit", "yes"}}), "fit");
  EXPECT_EQ(rejected_key(json::array()), "params");
}

TEST(Params, OcclusionShareFollowsTheLightUnlessGiven) {
  // Half under the uniform sky, all of it under every other light (params.h).
  EXPECT_DOUBLE_EQ(occlusion_share(params_from_json(json::object())), 1.0);
  EXPECT_DOUBLE_EQ(occlusion_share(params_from_json({{"lighting", {{"model", "uniform"}}}})), 0.5);
  EXPECT_DOUBLE_EQ(occlusion_share(params_from_json({{"lighting", {{"model", "top"}}}})), 1.0);
  const Params given =
      params_from_json({{"lighting", {{"model", "uniform"}}}, {"occlusion_share", 0.8}});
  EXPECT_DOUBLE_EQ(occlusion_share(given), 0.8);
  // As applied: the share is written out, and reads back the same under any light.
  const json out = params_to_json(params_from_json({{"lighting", {{"model", "uniform"}}}}));
  EXPECT_DOUBLE_EQ(out["occlusion_share"].get<double>(), 0.5);
  EXPECT_EQ(params_to_json(params_from_json(out)), out);
  EXPECT_DOUBLE_EQ(occlusion_share(params_from_json({{"occlusion_share", nullptr}})), 1.0);
}

TEST(Params, GlowGainFollowsTheLightUnlessGiven) {
  // 1.2 times the slabs' fit under the uniform sky, the fit itself under every other light.
  EXPECT_DOUBLE_EQ(glow_gain(params_from_json(json::object())), 1.0);
  EXPECT_DOUBLE_EQ(glow_gain(params_from_json({{"lighting", {{"model", "uniform"}}}})), 1.2);
  EXPECT_DOUBLE_EQ(glow_gain(params_from_json({{"lighting", {{"model", "top"}}}})), 1.0);
  EXPECT_DOUBLE_EQ(glow_gain(params_from_json({{"lighting", {{"model", "directional"}}}})), 1.0);
  EXPECT_DOUBLE_EQ(
      glow_gain(params_from_json({{"lighting", {{"model", "uniform"}}}, {"glow_gain", 0}})), 0.0);
  const json out = params_to_json(params_from_json({{"lighting", {{"model", "uniform"}}}}));
  EXPECT_DOUBLE_EQ(out["glow_gain"].get<double>(), 1.2);
  EXPECT_EQ(params_to_json(params_from_json(out)), out);
}

// An empty key once gave the empty key path "" (found by tests/fuzz/fuzz_params): the error
// names the object that holds it instead.
TEST(Params, AnEmptyKeyNamesItsObject) {
  EXPECT_EQ(rejected_key({{"", 1}}), "params");
  EXPECT_EQ(rejected_key({{"lighting", {{"", "top"}}}}), "lighting");
  try {
    params_from_json({{"scattering", {{"", 1}}}});
    FAIL();
  } catch (const ParamError& e) {
    EXPECT_STREQ(e.what(), "parameter 'scattering': has an empty key \"\"");
  }
}

TEST(Params, SizingChoicesAreExclusive) {
  EXPECT_NE(rejected_key({{"height_mm", 50}, {"scale", 2}}), "(accepted)");
  EXPECT_NE(rejected_key({{"height_mm", 50}, {"fit", true}}), "(accepted)");
  EXPECT_EQ(rejected_key({{"height_mm", 50}, {"fit", false}}), "(accepted)");
  EXPECT_EQ(rejected_key({{"height_mm", nullptr}, {"scale", 2}}), "(accepted)");
}

TEST(Params, MessageSaysWhatIsWrong) {
  try {
    params_from_json({{"rays", 8}});
    FAIL() << "accepted";
  } catch (const ParamError& e) {
    EXPECT_NE(std::string(e.what()).find("'rays'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("16"), std::string::npos) << e.what();
  }
}

// printer_model: what the part is sized, checked and estimated for (issue 16).
TEST(Params, ThePrinterModelSetsTheDefaultLayerAndTheLayerCheck) {
  EXPECT_EQ(params_from_json(json::object()).printer, default_profile());
  EXPECT_EQ(params_to_json(params_from_json(json::object()))["printer_model"], "z450");
  for (const PrinterProfile& profile : builtin_profiles()) {
    const Params p = params_from_json({{"printer_model", profile.name}});
    EXPECT_EQ(p.printer, profile);
    EXPECT_EQ(p.layer_mm, profile.layer_choices_mm.front()) << profile.name;
    EXPECT_EQ(params_to_json(p)["printer_model"], profile.name);
    EXPECT_EQ(params_to_json(params_from_json(params_to_json(p))), params_to_json(p));
  }
  EXPECT_EQ(rejected_key({{"printer_model", "hp-jet-fusion-580"}, {"layer_mm", 0.102}}),
            "layer_mm");
  EXPECT_EQ(rejected_key({{"printer_model", "projet-cjp-660pro"}, {"layer_mm", 0.1}}),
            "(accepted)");
  try {
    params_from_json({{"printer_model", "projet-cjp-660pro"}, {"layer_mm", 0.102}});
    FAIL() << "accepted";
  } catch (const ParamError& e) {
    EXPECT_NE(std::string(e.what()).find("must be 0.1 (the 3D Systems ProJet CJP 660Pro's"),
              std::string::npos)
        << e.what();
  }
}

TEST(Params, APrinterModelOfOnesOwnIsKeptWhole) {
  const json own = {{"name", "lab-cjp"},        {"volume_mm", {250, 380, 200}},
                    {"layer_mm", {0.125}},      {"speed", {{"mm_per_hour", {20, 24, 28}}}},
                    {"post_print_minutes", 60}, {"formats", {"ply"}}};
  const Params p = params_from_json({{"printer_model", own}});
  EXPECT_EQ(p.printer.name, "lab-cjp");
  EXPECT_EQ(p.layer_mm, 0.125);
  EXPECT_EQ(params_to_json(p)["printer_model"], own);
  // A built-in name with other figures is not that printer: it is written out whole.
  json changed = profile_to_json(default_profile());
  changed["volume_mm"] = {100, 100, 100};
  EXPECT_EQ(params_to_json(params_from_json({{"printer_model", changed}}))["printer_model"],
            changed);
  EXPECT_EQ(rejected_key({{"printer_model", "z650"}}), "printer_model");
  EXPECT_EQ(rejected_key({{"printer_model", 450}}), "printer_model");
  json broken = own;
  broken["volume_mm"] = {250, 380};
  EXPECT_EQ(rejected_key({{"printer_model", broken}}), "printer_model.volume_mm");
}

}  // namespace
}  // namespace countershade
