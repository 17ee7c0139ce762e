#pragma once
// Unit vertex normals from the faces around each vertex, weighted by face area or by the
// corner angle at the vertex. Faces of zero or non-finite area contribute nothing; a vertex
// without a contributing face gets the zero vector.

#include <vector>

#include "engine/base/mesh.h"
#include "engine/base/vec3.h"
#include "engine/geometry/vertex_adjacency.h"

namespace countershade {

enum class NormalWeighting { area, angle };

/// One unit normal per vertex (zero only where no face of positive area touches it).
std::vector<Vec3f> vertex_normals(const TriangleMesh& mesh, NormalWeighting weighting);
/// The same, reusing the faces around each vertex when they are already at hand.
std::vector<Vec3f> vertex_normals(const TriangleMesh& mesh, const VertexFaces& around,
                                  NormalWeighting weighting);

}  // namespace countershade
