#pragma once
// Internal to the mesh readers: the STL reader's entry points (ascii and binary).

#include "engine/io/detail/parse_input.h"
#include "engine/io/mesh_reader.h"

namespace countershade::detail {

ReadResult read_stl(const ParseInput& input);
/// Ascii or binary and the facet count, without reading the body.
MeshHeader probe_stl(const ParseInput& input);

}  // namespace countershade::detail
