#pragma once
// Internal to the mesh readers: the OFF reader's entry points.

#include <string_view>

#include "engine/io/detail/parse_input.h"
#include "engine/io/mesh_reader.h"

namespace countershade::detail {

ReadResult read_off(const ParseInput& input);
/// The header's counts, without reading the body.
MeshHeader probe_off(const ParseInput& input);
/// Whether a word is an OFF keyword (OFF, COFF, NOFF, STCNOFF, ...).
bool is_off_keyword(std::string_view word);

}  // namespace countershade::detail
