#pragma once
// A printer's build volume in mm. Its figures come from the printer's profile
// (engine/printers/builtin_profiles.h); there is no default here, so that no code sizes a part
// for a printer it did not choose.

namespace countershade {

/// X x Y x Z in mm, all positive in a profile.
struct BuildVolume {
  double x_mm = 0, y_mm = 0, z_mm = 0;

  bool operator==(const BuildVolume&) const = default;
};

}  // namespace countershade
