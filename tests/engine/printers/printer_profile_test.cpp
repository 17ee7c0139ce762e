// A printer profile of one's own, as JSON: every field read, written back to the same profile,
// and each kind of mistake refused with the field path that names it.
#include "engine/printers/printer_profile.h"

#include <string>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "engine/base/errors.h"
#include "engine/geometry/print_estimate.h"

namespace countershade {
namespace {

using nlohmann::json;

json lab_profile() {
  return json::parse(R"({"name": "lab-cjp", "description": "our CJP 660Pro, slow heads",
    "volume_mm": [250, 380, 200], "layer_mm": [0.1, 0.125],
    "speed": {"mm_per_hour": [20, 24, 28]}, "post_print_minutes": 60,
    "formats": ["ply", "vrml"]})");
}

std::string field_of(const json& j) {
  try {
    profile_from_json(j, "profiles[2]");
  } catch (const ParamError& e) {
    return e.key();
  }
  return "(accepted)";
}

TEST(PrinterProfile, ReadsEveryFieldAndWritesThemBack) {
  const PrinterProfile p = profile_from_json(lab_profile(), "profiles[0]");
  EXPECT_EQ(p.name, "lab-cjp");
  EXPECT_EQ(p.description, "our CJP 660Pro, slow heads");
  EXPECT_EQ(p.volume, (BuildVolume{250, 380, 200}));
  EXPECT_EQ(p.layer_choices_mm, (std::vector<double>{0.1, 0.125}));
  EXPECT_EQ(p.speed, (PrintSpeed{PrintSpeed::Unit::mm_per_hour, 20, 24, 28}));
  EXPECT_EQ(p.post_print_minutes, 60);
  EXPECT_EQ(p.formats, (std::vector<OutputFormat>{OutputFormat::ply, OutputFormat::vrml}));
  EXPECT_EQ(profile_to_json(p), lab_profile());
  EXPECT_TRUE(p.prints_layer(0.125));
  EXPECT_FALSE(p.prints_layer(0.102));
  EXPECT_EQ(p.layer_choices_text(), "0.1 or 0.125");
}

TEST(PrinterProfile, ItsFiguresMakeTheEstimate) {
  // 12.5 mm at 0.125 mm: 100 layers, 12.5 mm at 24, 28 and 20 mm an hour, then 60 minutes.
  const PrintEstimate e =
      estimate_print(12.5, 0.125, profile_from_json(lab_profile(), "profiles[0]"));
  EXPECT_EQ(e.layers, 100);
  EXPECT_NEAR(e.minutes_nominal, 12.5 / 24 * 60, 1e-9);
  EXPECT_NEAR(e.minutes_fastest, 12.5 / 28 * 60, 1e-9);
  EXPECT_NEAR(e.minutes_slowest, 12.5 / 20 * 60, 1e-9);
  EXPECT_EQ(e.drying_minutes, 60);
}

TEST(PrinterProfile, OptionalFieldsDefault) {
  json j = lab_profile();
  j.erase("description");
  j.erase("post_print_minutes");
  const PrinterProfile p = profile_from_json(j, "p");
  EXPECT_EQ(p.description, "");
  EXPECT_EQ(p.post_print_minutes, 0);
}

TEST(PrinterProfile, MistakesNameTheirField) {
  const auto with = [](const char* key, const json& value) {
    json j = lab_profile();
    j[key] = value;
    return field_of(j);
  };
  const auto without = [](const char* key) {
    json j = lab_profile();
    j.erase(key);
    return field_of(j);
  };
  EXPECT_EQ(field_of(json::array()), "profiles[2]");
  EXPECT_EQ(with("colour", true), "profiles[2].colour");
  for (const char* key : {"name", "volume_mm", "layer_mm", "speed", "formats"})
    EXPECT_EQ(without(key), std::string("profiles[2].") + key);
  EXPECT_EQ(with("name", "lab cjp"), "profiles[2].name");
  EXPECT_EQ(with("name", 7), "profiles[2].name");
  EXPECT_EQ(with("description", 7), "profiles[2].description");
  EXPECT_EQ(with("volume_mm", json::array({250, 380})), "profiles[2].volume_mm");
  EXPECT_EQ(with("volume_mm", json::array({250, -1, 200})), "profiles[2].volume_mm[1]");
  EXPECT_EQ(with("volume_mm", json::array({250, 380, "200"})), "profiles[2].volume_mm[2]");
  EXPECT_EQ(with("layer_mm", json::array()), "profiles[2].layer_mm");
  EXPECT_EQ(with("layer_mm", json::array({0.1, 0})), "profiles[2].layer_mm[1]");
  EXPECT_EQ(with("speed", json::parse(R"({"mm_per_minute": [1, 2, 3]})")),
            "profiles[2].speed.mm_per_minute");
  EXPECT_EQ(with("speed", json::parse(R"({"mm_per_hour": [1, 2]})")),
            "profiles[2].speed.mm_per_hour");
  EXPECT_EQ(with("speed", json::parse(R"({"mm_per_hour": [3, 2, 1]})")),
            "profiles[2].speed.mm_per_hour");
  EXPECT_EQ(with("speed", json::parse(R"({"mm_per_hour": [1, 0, 3]})")),
            "profiles[2].speed.mm_per_hour[1]");
  EXPECT_EQ(
      with("speed", json::parse(R"({"mm_per_hour": [1, 2, 3], "layers_per_minute": [1, 2, 3]})")),
      "profiles[2].speed");
  EXPECT_EQ(with("post_print_minutes", -1), "profiles[2].post_print_minutes");
  EXPECT_EQ(with("formats", json::array()), "profiles[2].formats");
  EXPECT_EQ(with("formats", json::array({"ply", "stl"})), "profiles[2].formats[1]");
  EXPECT_EQ(with("formats", json::array({"ply", "ply"})), "profiles[2].formats[1]");
}

TEST(PrinterProfile, FormatsAreTheWritersNames) {
  // A profile names its formats as --format does ("wrl" is vrml's other name).
  json j = lab_profile();
  j["formats"] = json::array({"3mf", "wrl", "obj"});
  EXPECT_EQ(
      profile_from_json(j, "p").formats,
      (std::vector<OutputFormat>{OutputFormat::threemf, OutputFormat::vrml, OutputFormat::obj}));
}

}  // namespace
}  // namespace countershade
