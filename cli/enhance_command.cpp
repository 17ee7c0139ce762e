// `countershade enhance`: counter-shade a scan and write the print file.
#include <cstdio>

#include <nlohmann/json.hpp>

#include "cli/arguments.h"
#include "cli/cli_run.h"
#include "cli/commands.h"
#include "cli/exit_code.h"
#include "cli/params_flags.h"
#include "cli/progress_display.h"
#include "engine/base/atomic_file.h"
#include "engine/base/errors.h"
#include "engine/pipeline/enhance.h"
#include "engine/pipeline/texture_stage.h"

namespace countershade::cli {
namespace {

bool has_output_extension(const std::filesystem::path& p) {
  auto ext = p.extension().string();
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".wrl" || ext == ".ply";
}

/// What a textured run wrote besides the print file: the PNGs a VRML refers to, or that the
/// PLY's vertex colours come from the counter-shaded texture.
void print_texture_lines(const std::filesystem::path& out, const Result& result) {
  if (!result.textured_mm || !result.report.texture) return;
  const auto& images = result.report.texture->images;
  const bool vrml = out.extension() != ".ply" && out.extension() != ".PLY";
  const std::vector<std::filesystem::path> files = texture_files(out, images.size());
  for (std::size_t i = 0; i < images.size(); ++i) {
    const TextureImageSummary& image = images[i];
    if (vrml) {
      std::printf("texture %s: %d x %d texels, %.3f mm per texel (from %s)\n", files[i].c_str(),
                  image.width, image.height, image.mm_per_texel, image.file.c_str());
    } else {
      std::printf(
          "vertex colours baked from the counter-shaded %s: %d x %d texels, %.3f mm per "
          "texel\n",
          image.file.c_str(), image.width, image.height, image.mm_per_texel);
    }
  }
}

}  // namespace

int run_enhance(Args args) {
  Arguments a(args);
  std::optional<std::string> out = a.value("-o");
  if (!out) out = a.value("--output");
  const auto report_path = a.value("--report");
  const auto fields_path = a.value("--fields");
  const auto threads = a.value("--threads");
  const bool quiet = a.flag("--quiet");
  const Params params = params_from_json(params_json_from(a));
  const auto inputs = a.positionals();
  if (inputs.size() != 1) throw UsageError("enhance takes exactly one INPUT mesh");
  if (!out) throw UsageError("enhance needs -o OUTPUT.wrl or OUTPUT.ply");
  if (!has_output_extension(*out))
    throw UsageError("-o " + *out + ": the output must end in .wrl or .ply");
  if (fields_path && std::filesystem::path(*fields_path).extension() != ".ply")
    throw UsageError("--fields " + *fields_path + ": the fields file must end in .ply");

  CliRun run(quiet, threads);
  const RunControl& control = run.control();
  ProgressDisplay& display = run.display();
  Result result = run.enhance(inputs[0], params);
  display.update(Stage::write, 0.0);
  control.checkpoint();
  try {
    write_result(*out, result);
    if (fields_path) write_fields(*fields_path, result);
    if (report_path) {
      result.report.output = std::filesystem::path(*out).filename().string();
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
        out->c_str(), result.mesh_mm.vertex_count(), result.mesh_mm.triangle_count(), size.x,
        size.y, size.z, result.estimate.layers, result.estimate.layer_mm,
        result.estimate.minutes_nominal, result.estimate.drying_minutes);
    print_texture_lines(*out, result);
    if (report_path) std::printf("report: %s\n", report_path->c_str());
    if (fields_path) std::printf("fields: %s\n", fields_path->c_str());
  }
  return to_int(ExitCode::ok);
}

}  // namespace countershade::cli
