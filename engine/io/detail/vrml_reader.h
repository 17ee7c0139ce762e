#pragma once
// Internal to the mesh readers: the VRML 2.0 (.wrl) reader's entry points.

#include <string_view>

#include "engine/io/detail/parse_input.h"
#include "engine/io/mesh_reader.h"

namespace countershade::detail {

ReadResult read_wrl(const ParseInput& input);
/// Checks the "#VRML V2.0 utf8" header; VRML declares no counts.
MeshHeader probe_wrl(const ParseInput& input);
/// Whether a file's first bytes are a VRML header (any version: the reader names the one it
/// refuses).
bool is_vrml_header(std::string_view head);

}  // namespace countershade::detail
