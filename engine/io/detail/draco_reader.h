#pragma once
// Internal to the mesh readers: the Draco (.drc) reader's entry points.

#include "engine/io/detail/parse_input.h"
#include "engine/io/mesh_reader.h"

namespace countershade::detail {

ReadResult read_drc(const ParseInput& input);
/// The encoded counts, without decoding the mesh.
MeshHeader probe_drc(const ParseInput& input);

}  // namespace countershade::detail
