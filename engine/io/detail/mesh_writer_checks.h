#pragma once
// Internal to the mesh writers: the checks both make before writing a byte, so that a caller's
// mistake (colours of the wrong length, a stray index) never produces a file ZPrint or a viewer
// would misread. These are programming errors, hence std::invalid_argument.

#include <span>
#include <stdexcept>
#include <string>
#include <string_view>

#include "engine/base/mesh.h"

namespace countershade::detail {

inline void check_writable(const TriangleMesh& mesh, std::span<const Color3f> colors,
                           bool colors_required, std::string_view function) {
  const std::string where(function);
  if ((colors_required || !colors.empty()) && colors.size() != mesh.vertex_count()) {
    throw std::invalid_argument(where + ": " + std::to_string(colors.size()) + " colours for " +
                                std::to_string(mesh.vertex_count()) + " vertices");
  }
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    if (!is_finite(mesh.positions[v])) {
      throw std::invalid_argument(where + ": vertex " + std::to_string(v) +
                                  " has a non-finite coordinate");
    }
  }
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (std::uint32_t v : mesh.triangles[t]) {
      if (v >= mesh.vertex_count()) {
        throw std::invalid_argument(where + ": triangle " + std::to_string(t) +
                                    " refers to vertex " + std::to_string(v) + " of " +
                                    std::to_string(mesh.vertex_count()));
      }
    }
  }
}

}  // namespace countershade::detail
