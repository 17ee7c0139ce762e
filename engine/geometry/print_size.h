#pragma once
// Sizing a part for the printer: a uniform scale to a target height in mm, a given scale
// factor, or the largest size that fits the build volume; optionally turned first so that its
// Z height is smallest (print time grows with Z only). The placed part sits with its bounding
// box's minimum corner at the origin, in millimetres.

#include <array>
#include <optional>
#include <span>

#include "engine/base/vec3.h"
#include "engine/printers/build_volume.h"
#include "engine/printers/builtin_profiles.h"

namespace countershade {

/// keep: the file's Z is up. y_up: the file's Y is up (many OBJ and glTF exports and scanning
/// tools), turned a quarter about X so the part stands as it was scanned. min_height: turned
/// so the Z height, and with it the print time, is smallest.
enum class Orientation { keep, y_up, min_height };

struct SizeRequest {
  std::optional<double> height_mm;  // final Z height
  std::optional<double> scale;      // mm per input unit
  bool fit = false;                 // the largest size that fits
  Orientation orient = Orientation::keep;
  /// With none of the above: this height, shrunk to fit if needed.
  double default_height_mm = 100.0;
};

struct BoundingBox {
  Vec3d min, max;
  Vec3d size() const { return max - min; }
};

struct Placement {
  std::array<std::array<double, 3>, 3> rotation{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};  // row-major
  double scale = 1.0;  // mm per input unit, applied after rotation
  Vec3d translation;   // mm, applied last
  BoundingBox box_mm;  // of the placed part: min is the origin
  bool shrunk_to_fit = false;

  Vec3f apply(const Vec3f& p) const;
  /// Normals turn with the rotation only (uniform scale keeps them unit).
  Vec3f apply_to_normal(const Vec3f& n) const;
};

BoundingBox bounding_box(std::span<const Vec3f> positions);

/// Chooses the placement; throws ParamError for contradictory or non-positive requests and
/// DoesNotFitError (naming the axis and the excess in mm) when the sized part is too large for
/// the volume (the chosen printer profile's).
Placement place_for_print(std::span<const Vec3f> positions, const SizeRequest& request,
                          const BuildVolume& volume = default_profile().volume);

}  // namespace countershade
