#pragma once
// Generated meshes with known answers for tests and benchmarks. All in millimetres.

#include <cstddef>

#include "engine/mesh.h"

namespace countershade::testing {

/// Square grid in the z = 0 plane, side_mm wide, centred on the origin, n x n quads, normals +Z.
TriangleMesh make_plane(double side_mm, int n);

/// Icosphere of the given radius (outward normals), subdivided `subdivisions` times
/// (20 * 4^s triangles). inward = true flips the winding (normals point to the centre).
TriangleMesh make_icosphere(double radius_mm, int subdivisions, bool inward = false);

/// A flat square plate (side_mm, z = 0, facing +Z) with a cylindrical pit of radius r and
/// depth h at its centre: floor disc at z = -h, wall, and the plate around it. The pit floor
/// has a vertex exactly at (0, 0, -h). `segments` around the circle.
TriangleMesh make_plate_with_pit(double side_mm, double radius_mm, double depth_mm, int segments,
                                 int floor_rings);

/// A floor (z = 0, facing +Z, x in [-side, 0]) meeting a perpendicular wall (the plane x = 0,
/// z in [0, side], facing -X) along the y axis. Grids are not welded along the seam.
TriangleMesh make_floor_and_wall(double side_mm, int n);

/// Bumpy sphere: icosphere whose radius is modulated by fine bumps of amplitude amp_mm.
TriangleMesh make_bumpy_sphere(double radius_mm, int subdivisions, double amp_mm, double frequency);

/// Index of the vertex nearest to p.
std::size_t nearest_vertex(const TriangleMesh& mesh, const Vec3f& p);

}  // namespace countershade::testing
