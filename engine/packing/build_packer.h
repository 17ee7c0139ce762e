#pragma once
// Packing finished parts into as few and as low printer builds as possible (issue 14).
//
// A powder printer spends the same time on a layer whatever it holds, so a build's print time
// is its height. The packer places taller parts first (then larger, by solid volume), each at
// the position and allowed turn where its top is lowest, then closes off the least empty
// space under it (the voxels between what is already there and the part's underside, lost for
// good since nothing goes under a part), then uses the least bed area (the bounding rectangle
// of all footprints), then lies deepest, nearest the bed's origin corner. Lowest top first
// fills the bed before anything stacks, and a part that must raise the build raises it least.
//
// How a part is placed: on voxel grids (voxel_mm, 1 mm by default). Each build keeps a
// heightmap, the top of everything placed in every column of the bed; a new part is lowered
// from above until its margin (gap_margin: the voxels whose boxes come closer than gap_mm to
// its solid's, so that parts end up at least gap_mm apart wherever their surfaces lie in their
// voxels) meets the heightmap or the bed.
//
// The rule against interlocking: a part only ever goes where nothing is above it in any column
// its margin covers. Taking the parts out in the reverse order of placement, each one can then
// be lifted straight up: everything above it was placed after it and has been taken out
// already. (Placement order is kept in the result.) The price is the space under overhangs,
// which stays empty.

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "engine/base/errors.h"
#include "engine/base/mesh.h"
#include "engine/base/run_control.h"
#include "engine/base/vec3.h"
#include "engine/geometry/print_size.h"
#include "engine/printers/builtin_profiles.h"
#include "engine/printers/printer_profile.h"

namespace countershade {

struct PackOptions {
  PrinterProfile printer = default_profile();  // its volume is the bed and the height limit
  double gap_mm = 2.0;    // least distance between parts, and from the bed's walls; 0 to 20
  double voxel_mm = 1.0;  // grid of the search; (0, 1]
  /// The turns about Z a part may take: none; quarter (0, 90, 180 and 270 degrees); free,
  /// every multiple of free_step_deg (15 degrees by default: 24 turns, six times the quarter
  /// turns' search, for parts whose footprints nest better at a slant).
  enum class Rotation { none, quarter, free };
  Rotation rotation = Rotation::quarter;
  int free_step_deg = 15;  // a divisor of 90 from 1 to 45, so that free includes the quarters
};

std::string_view rotation_name(PackOptions::Rotation rotation);
std::optional<PackOptions::Rotation> rotation_from_name(std::string_view name);
/// The turns, in degrees counter-clockwise about +Z, that the options allow (0 first).
std::vector<int> allowed_turns_deg(const PackOptions& options);

/// One finished part, placed and sized in mm (as the enhance job wrote it).
struct PackPart {
  std::string name;
  TriangleMesh mesh_mm;
};

struct PartPlacement {
  std::size_t part = 0;  // index into the parts given
  int rotation_deg = 0;  // counter-clockwise about +Z, before the offset; one of the allowed
  Vec3d offset_mm;       // where the turned part's bounding-box minimum goes in the build
  Vec3d size_mm;         // of the turned part
};

struct PackedBuild {
  std::vector<PartPlacement> placements;  // in placement order: take out in reverse
  double height_mm = 0;                   // of the highest part's top
  double parts_volume_mm3 = 0;            // the parts' solid voxels
  double bed_x_mm = 0, bed_y_mm = 0;      // the bounding rectangle of the footprints
};

struct PackResult {
  std::vector<PackedBuild> builds;
  double voxel_mm = 0;
  double margin_mm = 0;  // how far each part's margin reaches beyond its solid, along an axis
};

/// A part that fits the build volume in no allowed turn.
class PartDoesNotFitError : public Error {
 public:
  PartDoesNotFitError(std::size_t part, const std::string& name, const Vec3d& size_mm,
                      const BuildVolume& volume);
  std::size_t part() const { return part_; }

 private:
  std::size_t part_;
};

/// The packer's rule on a bounding box instead of voxels, for refusing a part before packing:
/// the box must fit the bed with the gap to every wall, straight or (when any turn is allowed)
/// turned a quarter, and be no taller than the volume. (A slanted turn that only free allows
/// is not tried here: such a part is refused early though the packer might have fitted it.) Throws
/// PartDoesNotFitError (part, name) when it does not. (The packer rounds sizes up to whole voxels,
/// so a part within a voxel of the limit may pass this and still not fit: pack_builds then throws.)
void require_box_fits(std::size_t part, const std::string& name, const Vec3d& size_mm,
                      const PackOptions& options);

/// Checks the options (ParamError naming "gap_mm", "voxel_mm" or "rotate_step_deg") and packs every
/// part into as many builds as needed. Reports Stage::packing; cancellable between parts.
PackResult pack_builds(std::span<const PackPart> parts, const PackOptions& options,
                       const RunControl& control = {});

/// The part's mesh as it sits in its build: turned, then moved by the offset.
TriangleMesh placed_part(const TriangleMesh& mesh_mm, const PartPlacement& placement);

}  // namespace countershade
