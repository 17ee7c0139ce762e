#pragma once
// The triangle mesh the engine works on: shared vertices and an index list, as read from a
// scan. Units are whatever the file used until print sizing turns them into millimetres.

#include <array>
#include <cstdint>
#include <vector>

#include "engine/base/color.h"
#include "engine/base/vec3.h"

namespace countershade {

using Triangle = std::array<std::uint32_t, 3>;

struct TriangleMesh {
  std::vector<Vec3f> positions;
  std::vector<Triangle> triangles;
  /// Per-vertex colours from the scan: empty, or exactly one per position.
  std::vector<Color3f> colors;

  std::size_t vertex_count() const { return positions.size(); }
  std::size_t triangle_count() const { return triangles.size(); }
  bool has_colors() const { return !colors.empty(); }
};

}  // namespace countershade
