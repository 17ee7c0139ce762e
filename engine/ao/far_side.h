#pragma once
// The far side of a part: per vertex, where the ray from the vertex along its inward normal
// (-n) leaves the part again. Its distance is the part's thickness there, which the print
// model's thin light needs (engine/shading/thin_light.h), and the hit says where on the far
// surface to read a field.

#include <optional>
#include <span>
#include <vector>

#include "engine/ao/ray_scene.h"
#include "engine/base/mesh.h"
#include "engine/base/run_control.h"
#include "engine/base/vec3.h"

namespace countershade {

/// Nothing where the ray meets no surface within max_mm, or meets one whose face turns towards
/// it (the vertex is not inside a closed part there: an open scan or a flipped face). mesh_mm
/// is the scene's mesh, normals unit vertex normals. Checks cancellation.
std::vector<std::optional<RayHit>> far_sides(const RayScene& scene, const TriangleMesh& mesh_mm,
                                             std::span<const Vec3f> normals, double max_mm,
                                             const RunControl& control = {});

/// The distance to each far side, +infinity where there is none.
std::vector<float> far_side_distances(std::span<const std::optional<RayHit>> far);

/// A per-vertex field read at each far side (interpolated over the hit triangle), 0 where
/// there is none.
std::vector<float> at_far_sides(const TriangleMesh& mesh_mm,
                                std::span<const std::optional<RayHit>> far,
                                std::span<const float> field);

}  // namespace countershade
