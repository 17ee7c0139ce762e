// `countershade enhance`: counter-shade a scan and write the print file.
#include <cstdio>
#include <utility>

#include <nlohmann/json.hpp>

#include "cli/arguments.h"
#include "cli/cli_run.h"
#include "cli/commands.h"
#include "cli/exit_code.h"
#include "cli/params_flags.h"
#include "cli/progress_display.h"
#include "engine/base/atomic_file.h"
#include "engine/base/errors.h"
#include "engine/io/output_format.h"
#include "engine/pipeline/enhance.h"
#include "engine/pipeline/texture_stage.h"

namespace countershade::cli {
namespace {

/// The output path and its format: -o's extension, which --format must agree with; an -o
/// without an extension gets the --format's, else the printer profile's preferred format.
/// UsageError (exit 2) otherwise.
std::pair<std::filesystem::path, OutputFormat> output_and_format(
    const std::string& out, const std::optional<std::string>& format_flag,
    OutputFormat printer_preferred) {
  std::optional<OutputFormat> requested;
  if (format_flag) {
    requested = parse_output_format(*format_flag);
    if (!requested) throw UsageError("--format " + *format_flag + ": use " + output_format_names());
  }
  std::filesystem::path path(out);
  try {
    const OutputFormat format = resolve_output_format(path, requested, printer_preferred);
    if (!path.has_extension()) path += std::string(output_extension(format));
    return {path, format};
  } catch (const ParamError& e) {
    throw UsageError((e.key() == "format" ? "--format " + *format_flag : "-o " + out) + ": " +
                     e.what());
  }
}

/// What a textured run wrote besides the print file: the PNGs a VRML refers to, that the 3MF
/// holds the counter-shaded images, or that the PLY's or OBJ's vertex colours come from them.
void print_texture_lines(const std::filesystem::path& out, OutputFormat format,
                         const Result& result) {
  if (!result.textured_mm || !result.report.texture) return;
  const auto& images = result.report.texture->images;
  const std::vector<std::filesystem::path> files = texture_files(out, images.size());
  for (std::size_t i = 0; i < images.size(); ++i) {
    const TextureImageSummary& image = images[i];
    if (format == OutputFormat::vrml) {
      std::printf("texture %s: %d x %d texels, %.3f mm per texel (from %s)\n", files[i].c_str(),
                  image.width, image.height, image.mm_per_texel, image.file.c_str());
    } else if (format == OutputFormat::threemf) {
      std::printf("texture %zu inside %s: %d x %d texels, %.3f mm per texel (from %s)\n", i + 1,
                  out.c_str(), image.width, image.height, image.mm_per_texel, image.file.c_str());
    } else {
      std::printf(
          "vertex colours baked from the counter-shaded %s: %d x %d texels, %.3f mm per "
          "texel\n",
          image.file.c_str(), image.width, image.height, image.mm_per_texel);
    }
  }
  const TextureSummary& t = *result.report.texture;
  if (t.resolution == TextureResolution::texel)
    std::printf(
        "texture shading: %zu texels from %zu shading points at most %.3f mm apart (asked "
        "%.3f mm%s)\n",
        t.texels_shaded, t.shading_vertices, t.longest_edge_mm, t.texel_mm,
        t.budget_reached ? ", stopped by the vertex budget" : "");
  else
    std::printf("texture shading: %zu texels, interpolated from the vertices\n", t.texels_shaded);
}

}  // namespace

int run_enhance(Args args) {
  Arguments a(args);
  std::optional<std::string> out = a.value("-o");
  if (!out) out = a.value("--output");
  const auto format_flag = a.value("--format");
  const auto report_path = a.value("--report");
  const auto fields_path = a.value("--fields");
  const auto threads = a.value("--threads");
  const bool quiet = a.flag("--quiet");
  const Params params = params_from_json(params_json_from(a));
  const auto inputs = a.positionals();
  if (inputs.size() != 1) throw UsageError("enhance takes exactly one INPUT mesh");
  if (!out) throw UsageError("enhance needs -o OUTPUT.wrl, .ply, .3mf or .obj");
  const auto [output, format] =
      output_and_format(*out, format_flag, params.printer.formats.front());
  if (fields_path && std::filesystem::path(*fields_path).extension() != ".ply")
    throw UsageError("--fields " + *fields_path + ": the fields file must end in .ply");

  CliRun run(quiet, threads);
  const RunControl& control = run.control();
  ProgressDisplay& display = run.display();
  Result result = run.enhance(inputs[0], params);
  display.update(Stage::write, 0.0);
  control.checkpoint();
  try {
    write_result(output, result, format);
    if (fields_path) write_fields(*fields_path, result);
    if (report_path) {
      result.report.output = output.filename().string();
      write_file_atomically(*report_path, to_json(result.report).dump(2) + "\n");
    }
  } catch (const IoError& e) {
    // Exit code 3 is for unreadable input; a failed write is a plain failure.
    throw std::runtime_error(std::string("cannot write the output: ") + e.what());
  }
  display.update(Stage::write, 1.0);
  display.close();

  if (!quiet) {
    const Vec3d& size = result.report.estimate.size_mm;
    std::printf(
        "wrote %s: %zu vertices, %zu triangles, %.1f x %.1f x %.1f mm, %ld layers of %.3f mm, "
        "about %.0f min to print (+%.0f min drying)\n",
        output.c_str(), result.mesh_mm.vertex_count(), result.mesh_mm.triangle_count(), size.x,
        size.y, size.z, result.estimate.layers, result.estimate.layer_mm,
        result.estimate.minutes_nominal, result.estimate.drying_minutes);
    print_texture_lines(output, format, result);
    if (report_path) std::printf("report: %s\n", report_path->c_str());
    if (fields_path) std::printf("fields: %s\n", fields_path->c_str());
  }
  return to_int(ExitCode::ok);
}

}  // namespace countershade::cli
