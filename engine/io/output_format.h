#pragma once
// The print file formats the engine writes, their names (the CLI's --format, a printer
// profile's list) and file extensions, and the one rule that picks the format of an output:
// the file's extension, which an explicitly requested format must agree with.

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace countershade {

enum class OutputFormat {
  vrml,     // .wrl: VRML 2.0, the Z450's ZPrint
  ply,      // .ply: binary PLY with vertex colours
  threemf,  // .3mf: 3MF with the Materials and Properties extension's colours
  obj,      // .obj: OBJ with `v x y z r g b` colours
};

/// "vrml", "ply", "3mf", "obj".
std::string_view output_format_name(OutputFormat format);
/// ".wrl", ".ply", ".3mf", ".obj".
std::string_view output_extension(OutputFormat format);
/// The format of a name as output_format_name spells it ("wrl" for vrml too), any case.
std::optional<OutputFormat> parse_output_format(std::string_view name);
/// The format of the path's extension, any case; none for no or another extension.
std::optional<OutputFormat> output_format_of(const std::filesystem::path& path);
/// "vrml, ply, 3mf or obj", for messages.
std::string output_format_names();

/// The format to write `path` in: its extension's, which `requested` must agree with. A path
/// without an extension takes `requested`, else `fallback` (a printer's preferred format).
/// Throws ParamError("format") when the extension and `requested` disagree, ParamError("output")
/// for another extension, or none and no format to take.
OutputFormat resolve_output_format(const std::filesystem::path& path,
                                   std::optional<OutputFormat> requested,
                                   std::optional<OutputFormat> fallback = std::nullopt);

}  // namespace countershade
