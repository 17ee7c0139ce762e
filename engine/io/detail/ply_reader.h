#pragma once
// Internal to the mesh readers: the PLY reader's entry points (ascii and binary, both byte orders).

#include <vector>

#include "engine/io/detail/parse_input.h"
#include "engine/io/mesh_reader.h"

namespace countershade::detail {

ReadResult read_ply(const ParseInput& input);
/// read_ply that also collects the other scalar vertex properties.
ReadResult read_ply_fields(const ParseInput& input, std::vector<VertexFieldValues>* fields);
/// The header's counts and encoding, without reading the body.
MeshHeader probe_ply(const ParseInput& input);

}  // namespace countershade::detail
