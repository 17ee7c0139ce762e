#pragma once
// Exact distances between triangle meshes, for checking what the packer promises (parts at
// least the gap apart) with geometry it does not use: no voxels, triangle against triangle.

#include <array>

#include "engine/base/mesh.h"
#include "engine/base/vec3.h"

namespace countershade::testing {

using TriangleCorners = std::array<Vec3d, 3>;

/// The distance between two axis-aligned boxes given by their corners; 0 when they overlap.
double box_distance(const Vec3d& a_lo, const Vec3d& a_hi, const Vec3d& b_lo, const Vec3d& b_hi);

/// The least distance between two solid triangles; 0 when they touch or cross.
double triangle_distance(const TriangleCorners& a, const TriangleCorners& b);

/// The least distance between any triangle of `a` and any of `b`, searched only up to
/// `limit`: returns min(distance, limit). Box trees over both meshes keep it to the pairs of
/// triangles whose boxes are nearer than the best distance found so far.
double mesh_distance_up_to(const TriangleMesh& a, const TriangleMesh& b, double limit);

}  // namespace countershade::testing
