#pragma once
// Generated meshes with known answers for tests and benchmarks. All in millimetres.

#include <cstddef>
#include <vector>

#include "engine/base/mesh.h"

namespace countershade::testing {

/// Square grid in the z = 0 plane, side_mm wide, centred on the origin, n x n quads, normals +Z.
TriangleMesh make_plane(double side_mm, int n);

/// Axis-aligned box from lo to hi: 8 corners (corner i has hi.x when bit 0 of i is set, hi.y
/// for bit 1, hi.z for bit 2) and 12 outward triangles.
TriangleMesh make_box(const Vec3f& lo, const Vec3f& hi);

/// Icosphere of the given radius (outward normals), subdivided `subdivisions` times
/// (20 * 4^s triangles). inward = true flips the winding (normals point to the centre).
TriangleMesh make_icosphere(double radius_mm, int subdivisions, bool inward = false);

/// A flat square plate (side_mm, z = 0, facing +Z) with a cylindrical pit of radius r and
/// depth h at its centre: floor disc at z = -h (facing +Z), wall (facing the axis), and the
/// plate around it, welded into one surface. The pit floor has a single vertex exactly at
/// (0, 0, -h). `segments` around the circle; the opening is the inscribed polygon.
TriangleMesh make_plate_with_pit(double side_mm, double radius_mm, double depth_mm, int segments,
                                 int floor_rings);

/// A floor (z = 0, facing +Z, x in [-side, -gap]) in front of a perpendicular wall (the plane
/// x = 0, y and z in [-side/2, side/2] x [0, side], facing -X). The floor stops gap_fraction *
/// side short of the wall, so its foot vertices, (-gap, y, 0), cast rays from in front of the
/// wall rather than from inside its plane. A foot vertex at y = 0 sees the open half sky only:
/// its accessibility is 0.5 up to the rays that pass around the wall's far edges, a fraction
/// of the order of gap / side.
TriangleMesh make_floor_and_wall(double side_mm, int n, double gap_fraction = 1e-4);

/// Bumpy sphere: icosphere whose radius is modulated by fine bumps of amplitude amp_mm.
TriangleMesh make_bumpy_sphere(double radius_mm, int subdivisions, double amp_mm, double frequency);

/// Bumpy sphere from a cube whose faces are n x n grids, projected to the sphere (about
/// 6 n^2 vertices: n = 408 gives a million), the same bumps as make_bumpy_sphere.
TriangleMesh make_bumpy_cube_sphere(double radius_mm, int n, double amp_mm, double frequency);

/// Merges vertices closer than tolerance_mm (per axis, on a grid), drops the faces that become
/// degenerate and the vertices no face uses. Returns the number of vertices removed.
std::size_t weld_vertices(TriangleMesh& mesh, double tolerance_mm);

/// Area-weighted unit vertex normals from the winding (zero for unused vertices): a small
/// stand-in for the engine's prepare step in tests that only need normals.
std::vector<Vec3f> area_weighted_normals(const TriangleMesh& mesh);

/// Index of the vertex nearest to p.
std::size_t nearest_vertex(const TriangleMesh& mesh, const Vec3f& p);

}  // namespace countershade::testing
