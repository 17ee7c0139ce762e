// Every built-in printer profile walked through what follows the printer: sizing (--fit gives
// the largest uniform scale that fits that profile's volume, on a hand-made box and on the
// sample bunny), the fit check (DoesNotFitError naming the axis and the excess), the layer check
// and the estimates, against answers worked out by hand from each profile's published figures
// (deploy/printers.md).
#include "engine/printers/builtin_profiles.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "engine/base/errors.h"
#include "engine/geometry/print_estimate.h"
#include "engine/geometry/print_size.h"
#include "support/geometry_meshes.h"

namespace countershade {
namespace {

/// The fit scale is this much below the exact limit (print_size.cpp's kFitMargin), so that the
/// placed float coordinates stay inside.
constexpr double kFitMargin = 1e-6;

double limit(const BuildVolume& v, int axis) {
  return axis == 0 ? v.x_mm : axis == 1 ? v.y_mm : v.z_mm;
}

/// The largest uniform scale that puts a box of these extents inside the volume unturned.
double largest_scale(const Vec3d& extent, const BuildVolume& v) {
  double s = INFINITY;
  for (int i = 0; i < 3; ++i) s = std::min(s, limit(v, i) / extent[i]);
  return s;
}

/// Fit with the part kept as it is: the scale is the largest that fits, to the margin, the
/// limiting axis fills the volume and none exceeds it.
void expect_fits_exactly(std::span<const Vec3f> positions, const PrinterProfile& profile) {
  SizeRequest fit;
  fit.fit = true;
  const Placement p = place_for_print(positions, fit, profile.volume);
  const BoundingBox in = bounding_box(positions);
  const double expected = largest_scale(in.size(), profile.volume);
  EXPECT_NEAR(p.scale, expected, 2 * kFitMargin * expected) << profile.name;
  double fullest = 0;
  for (int i = 0; i < 3; ++i) {
    EXPECT_LE(p.box_mm.size()[i], limit(profile.volume, i)) << profile.name << " axis " << i;
    fullest = std::max(fullest, p.box_mm.size()[i] / limit(profile.volume, i));
  }
  EXPECT_NEAR(fullest, 1.0, 2 * kFitMargin) << profile.name;
}

TEST(BuiltinProfiles, TheDefaultIsTheZ450WithTodaysFigures) {
  const PrinterProfile& z = default_profile();
  EXPECT_EQ(z.name, "z450");
  EXPECT_EQ(z.volume, (BuildVolume{203, 254, 204}));
  EXPECT_EQ(z.layer_choices_mm, (std::vector<double>{0.102, 0.089}));
  EXPECT_EQ(z.speed, (PrintSpeed{PrintSpeed::Unit::layers_per_minute, 2, 3.3, 4}));
  EXPECT_EQ(z.post_print_minutes, 90);
  EXPECT_EQ(z.formats, (std::vector<OutputFormat>{OutputFormat::vrml, OutputFormat::ply}));
  EXPECT_EQ(&builtin_profiles().front(), &z);
}

TEST(BuiltinProfiles, NamesAreUniqueAndFoundAndEveryProfileIsComplete) {
  std::set<std::string> names;
  for (const PrinterProfile& p : builtin_profiles()) {
    EXPECT_TRUE(names.insert(p.name).second) << p.name;
    EXPECT_EQ(find_builtin_profile(p.name), &p);
    EXPECT_EQ(&builtin_profile(p.name, "model"), &p);
    EXPECT_FALSE(p.description.empty()) << p.name;
    EXPECT_FALSE(p.layer_choices_mm.empty()) << p.name;
    EXPECT_FALSE(p.formats.empty()) << p.name;
    EXPECT_GT(p.speed.slowest, 0) << p.name;
    EXPECT_LE(p.speed.slowest, p.speed.nominal) << p.name;
    EXPECT_LE(p.speed.nominal, p.speed.fastest) << p.name;
    // What the config and the page read back is the same profile.
    EXPECT_EQ(profile_from_json(profile_to_json(p), "p"), p) << p.name;
    EXPECT_EQ(printer_model_param(p), p.name);
  }
  EXPECT_GE(builtin_profiles().size(), 3u);  // the Z450 and at least two current printers
  EXPECT_EQ(find_builtin_profile("z650"), nullptr);
  try {
    builtin_profile("z650", "printers[0].model");
    FAIL() << "an unknown model was accepted";
  } catch (const ParamError& e) {
    EXPECT_EQ(e.key(), "printers[0].model");
    EXPECT_NE(std::string(e.what()).find("hp-jet-fusion-580"), std::string::npos) << e.what();
  }
}

TEST(BuiltinProfiles, FitFillsEachProfilesVolumeOnABox) {
  // Three boxes, each limited by another axis on most printers.
  for (const Vec3d& size : {Vec3d{1, 2, 4}, Vec3d{4, 1, 2}, Vec3d{2, 4, 1}}) {
    const TriangleMesh box = testing::make_box(size.x, size.y, size.z);
    for (const PrinterProfile& p : builtin_profiles()) expect_fits_exactly(box.positions, p);
  }
}

TEST(BuiltinProfiles, FitFillsEachProfilesVolumeOnTheBunny) {
  const std::optional<TriangleMesh> bunny = testing::load_bunny();
  if (!bunny) GTEST_SKIP() << "../shared/meshes/stanford-bunny.obj not found; the bunny is skipped";
  for (const PrinterProfile& p : builtin_profiles()) expect_fits_exactly(bunny->positions, p);
}

TEST(BuiltinProfiles, AHeightIsKeptAndTheDefaultShrinksToEachVolume) {
  const TriangleMesh post = testing::make_box(1, 1, 10);
  for (const PrinterProfile& p : builtin_profiles()) {
    SizeRequest half;
    half.height_mm = p.volume.z_mm / 2;
    EXPECT_NEAR(place_for_print(post.positions, half, p.volume).box_mm.size().z, p.volume.z_mm / 2,
                1e-9)
        << p.name;
    // No sizing asked: 100 mm tall, unless that is more than the printer builds.
    SizeRequest none;
    none.default_height_mm = 1000;
    const Placement shrunk = place_for_print(post.positions, none, p.volume);
    EXPECT_TRUE(shrunk.shrunk_to_fit) << p.name;
    EXPECT_NEAR(shrunk.box_mm.size().z, p.volume.z_mm, 1e-3) << p.name;
  }
}

TEST(BuiltinProfiles, TooLargeForAProfileNamesTheAxisAndTheExcess) {
  const TriangleMesh post = testing::make_box(1, 1, 10);  // 10 % of its height wide
  const TriangleMesh bar = testing::make_box(10, 1, 1);   // along X
  for (const PrinterProfile& p : builtin_profiles()) {
    SizeRequest tall;
    tall.height_mm = p.volume.z_mm + 5;
    try {
      place_for_print(post.positions, tall, p.volume);
      ADD_FAILURE() << p.name << ": a post 5 mm taller than the volume fitted";
    } catch (const DoesNotFitError& e) {
      EXPECT_EQ(e.axis(), 'Z') << p.name;
      EXPECT_NEAR(e.excess_mm(), 5.0, 1e-9) << p.name;
      EXPECT_NEAR(e.limit_mm(), p.volume.z_mm, 1e-12) << p.name;
    }
    SizeRequest wide;
    wide.scale = (p.volume.x_mm + 7) / 10;
    try {
      place_for_print(bar.positions, wide, p.volume);
      ADD_FAILURE() << p.name << ": a bar 7 mm longer than X fitted";
    } catch (const DoesNotFitError& e) {
      EXPECT_EQ(e.axis(), 'X') << p.name;
      EXPECT_NEAR(e.excess_mm(), 7.0, 1e-9) << p.name;
    }
  }
}

/// A 10 mm part at the profile's default layer, worked out by hand from its figures.
struct KnownEstimate {
  long layers;
  double nominal, fastest, slowest, post;
};

TEST(BuiltinProfiles, EstimatesFollowEachProfilesFigures) {
  const std::map<std::string, KnownEstimate> known{
      // 10 / 0.102 = 98.04 -> 99 layers at 3.3, 4 and 2 layers a minute; 90 minutes' drying.
      {"z450", {99, 30.0, 24.75, 49.5, 90}},
      // 100 layers of 0.1 mm = 10 mm at 28 mm an hour = 21.43 minutes.
      {"projet-cjp-660pro", {100, 600.0 / 28, 600.0 / 28, 600.0 / 28, 0}},
      // 10 mm at 10, 15 and 5 mm an hour.
      {"projet-cjp-860pro", {100, 60.0, 40.0, 120.0, 0}},
      // 125 layers of 0.08 mm = 10 mm at 28.8 mm an hour = 20.83 minutes.
      {"hp-jet-fusion-580", {125, 600.0 / 28.8, 600.0 / 28.8, 600.0 / 28.8, 0}},
  };
  EXPECT_EQ(known.size(), builtin_profiles().size()) << "a profile without known answers";
  for (const PrinterProfile& p : builtin_profiles()) {
    ASSERT_TRUE(known.contains(p.name)) << p.name;
    const KnownEstimate& k = known.at(p.name);
    const PrintEstimate e = estimate_print(10.0, p.layer_choices_mm.front(), p);
    EXPECT_EQ(e.layers, k.layers) << p.name;
    EXPECT_NEAR(e.minutes_nominal, k.nominal, 1e-9) << p.name;
    EXPECT_NEAR(e.minutes_fastest, k.fastest, 1e-9) << p.name;
    EXPECT_NEAR(e.minutes_slowest, k.slowest, 1e-9) << p.name;
    EXPECT_EQ(e.drying_minutes, k.post) << p.name;
  }
}

TEST(BuiltinProfiles, ALayerOfAnotherPrinterIsRefusedNamingTheChoices) {
  for (const PrinterProfile& p : builtin_profiles())
    for (const double layer : p.layer_choices_mm) EXPECT_NO_THROW(estimate_print(1.0, layer, p));
  try {
    estimate_print(10.0, 0.102, *find_builtin_profile("hp-jet-fusion-580"));
    FAIL() << "the Z450's layer was accepted for the HP";
  } catch (const ParamError& e) {
    EXPECT_EQ(e.key(), "layer_mm");
    EXPECT_NE(std::string(e.what()).find("0.08"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace countershade
