#pragma once
// A part as the packer sees it: the solid it fills, on a regular grid of cubic voxels in mm.
//
// voxelize_solid marks every voxel that a triangle touches (an exact triangle-box overlap test,
// so the surface is covered without gaps however coarse the grid), then fills what the outside
// cannot reach through empty voxels. Scans are rarely watertight: a hole smaller than a voxel
// does not leak; through a larger one the fill would leak inside, so an empty voxel that meets
// the surface along five of the six axis directions counts as inside too (open pockets, such
// as a cup's inside, then count as solid: larger, never smaller, the safe side for packing).
//
// Margins (gap_margin) keep the part's own grid inside them at an offset, so a placement of
// the part is also a placement of its margin.

#include <cstdint>
#include <vector>

#include "engine/base/mesh.h"

namespace countershade {

struct VoxelGrid {
  int nx = 0, ny = 0, nz = 0;
  double voxel_mm = 1.0;
  std::vector<std::uint8_t> filled;  // x fastest, then y, then z; 1 = solid

  bool empty() const { return filled.empty(); }
  std::size_t index(int x, int y, int z) const {
    return (static_cast<std::size_t>(z) * static_cast<std::size_t>(ny) +
            static_cast<std::size_t>(y)) *
               static_cast<std::size_t>(nx) +
           static_cast<std::size_t>(x);
  }
  bool at(int x, int y, int z) const { return filled[index(x, y, z)] != 0; }
  std::size_t count() const;
};

/// The solid of a mesh in mm; the grid covers its bounding box, voxel (0,0,0) at the box's
/// minimum corner (the origin for a part placed by print sizing or quarter_turn). Throws
/// ParamError("voxel_mm") for a non-positive voxel or one that would make the grid larger than
/// the memory budget (2^31 voxels).
VoxelGrid voxelize_solid(const TriangleMesh& mesh_mm, double voxel_mm);

/// The voxels a second solid must stay out of for the two to be at least gap_voxels voxels
/// apart: every voxel whose box lies closer than gap_voxels to the box of one of the grid's
/// solid voxels (and the solid itself). A surface lies inside the boxes of its voxels
/// (voxelize_solid marks every voxel a triangle touches), so two solids kept out of each
/// other's margins have surfaces at least the gap apart, and not a voxel more than the boxes
/// need: along an axis, solid voxels end up exactly ceil(gap) voxels of space apart. The grid
/// grows by gap_margin_extent on every side so nothing is cut: the input's voxel (x, y, z) is
/// the result's (x + r, y + r, z + r). Throws ParamError("gap_mm") for a negative gap.
VoxelGrid gap_margin(const VoxelGrid& grid, double gap_voxels);
/// How far gap_margin reaches beyond the solid, in voxels along an axis: 0 for no gap, else the
/// largest integer below gap_voxels + 1.
int gap_margin_extent(double gap_voxels);

/// The mesh turned by quarter_turns x 90 degrees counter-clockwise about +Z and moved so its
/// bounding box starts at the origin. (The packer voxelises each turn of a part afresh rather
/// than turning a grid, so the grid and the mesh it places agree to the last voxel.)
TriangleMesh quarter_turn(const TriangleMesh& mesh_mm, int quarter_turns);
/// The same for any whole number of degrees: multiples of 90 exactly as quarter_turn, others
/// through cos and sin in double precision (to a few 1e-6 mm on a part of the bed's size).
TriangleMesh turn_about_z(const TriangleMesh& mesh_mm, int degrees);

}  // namespace countershade
