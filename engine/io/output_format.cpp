#include "engine/io/output_format.h"

#include <array>
#include <cctype>

#include "engine/base/errors.h"

namespace countershade {
namespace {

struct FormatNames {
  OutputFormat format;
  std::string_view name;
  std::string_view extension;
};

constexpr std::array<FormatNames, 4> kFormats{{
    {OutputFormat::vrml, "vrml", ".wrl"},
    {OutputFormat::ply, "ply", ".ply"},
    {OutputFormat::threemf, "3mf", ".3mf"},
    {OutputFormat::obj, "obj", ".obj"},
}};

std::string lower(std::string_view text) {
  std::string out(text);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

const FormatNames& names_of(OutputFormat format) {
  for (const FormatNames& names : kFormats)
    if (names.format == format) return names;
  return kFormats[0];  // unreachable: every enumerator is listed
}

}  // namespace

std::string_view output_format_name(OutputFormat format) {
  return names_of(format).name;
}

std::string_view output_extension(OutputFormat format) {
  return names_of(format).extension;
}

std::optional<OutputFormat> parse_output_format(std::string_view name) {
  const std::string key = lower(name);
  if (key == "wrl") return OutputFormat::vrml;
  for (const FormatNames& names : kFormats)
    if (key == names.name) return names.format;
  return std::nullopt;
}

std::optional<OutputFormat> output_format_of(const std::filesystem::path& path) {
  const std::string extension = lower(path.extension().string());
  for (const FormatNames& names : kFormats)
    if (extension == names.extension) return names.format;
  return std::nullopt;
}

std::string output_format_names() {
  return "vrml (.wrl), ply (.ply), 3mf (.3mf) or obj (.obj)";
}

OutputFormat resolve_output_format(const std::filesystem::path& path,
                                   std::optional<OutputFormat> requested,
                                   std::optional<OutputFormat> fallback) {
  const std::string extension = path.extension().string();
  if (extension.empty()) {
    if (requested) return *requested;
    if (fallback) return *fallback;
    throw ParamError("output", "'" + path.string() +
                                   "' has no extension to tell its format: end it in .wrl, "
                                   ".ply, .3mf or .obj, or name a format");
  }
  const auto by_extension = output_format_of(path);
  if (!by_extension)
    throw ParamError("output", "unsupported output format '" + extension + "' of '" +
                                   path.string() + "' (use " + output_format_names() + ")");
  if (requested && *requested != *by_extension)
    throw ParamError("format", "the format " + std::string(output_format_name(*requested)) +
                                   " disagrees with the extension of '" + path.string() +
                                   "', which is " + std::string(output_format_name(*by_extension)) +
                                   "'s");
  return *by_extension;
}

}  // namespace countershade
