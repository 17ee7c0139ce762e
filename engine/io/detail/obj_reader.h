#pragma once
// Internal to the mesh readers: the Wavefront OBJ reader's entry point.

#include "engine/io/detail/parse_input.h"
#include "engine/io/mesh_reader.h"

namespace countershade::detail {

ReadResult read_obj(const ParseInput& input);

}  // namespace countershade::detail
