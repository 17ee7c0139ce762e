// `countershade pack`: finished parts (the PLY files enhance wrote, in mm with their colours)
// packed into as few builds of the printer (--printer-model, the Z450 by default) as possible,
// each written as one VRML file that the printer's software reads as one job, with a build
// report.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/arguments.h"
#include "cli/cli_run.h"
#include "cli/commands.h"
#include "cli/exit_code.h"
#include "cli/params_flags.h"
#include "engine/base/errors.h"
#include "engine/builds/pack_build.h"
#include "engine/geometry/print_estimate.h"
#include "engine/io/output_format.h"

namespace countershade::cli {
namespace {

struct PackCommand {
  std::vector<std::string> inputs;
  std::filesystem::path output;
  std::optional<std::string> report;
  std::optional<std::filesystem::path> top_picture, side_picture;  // PNG, per build
  PackOptions options;
  std::optional<double> layer_mm;  // the printer's first without --layer-mm
  bool quiet = false;
  std::optional<std::string> threads;
};

PackCommand pack_command(Args args) {
  Arguments a(args);
  PackCommand c;
  std::optional<std::string> out = a.value("-o");
  if (!out) out = a.value("--output");
  c.report = a.value("--report");
  for (const auto& [flag, picture] :
       {std::pair{"--preview", &c.top_picture}, std::pair{"--preview-side", &c.side_picture}}) {
    if (const auto value = a.value(flag)) {
      if (std::filesystem::path(*value).extension() != ".png")
        throw UsageError(std::string(flag) + " " + *value + ": the picture must end in .png");
      *picture = *value;
    }
  }
  if (const auto gap = a.value("--gap-mm"))
    c.options.gap_mm = Arguments::to_number(*gap, "--gap-mm");
  if (const auto voxel = a.value("--voxel-mm"))
    c.options.voxel_mm = Arguments::to_number(*voxel, "--voxel-mm");
  if (const auto layer = a.value("--layer-mm"))
    c.layer_mm = Arguments::to_number(*layer, "--layer-mm");
  c.options.printer = printer_model_from(a);
  if (!c.layer_mm) c.layer_mm = c.options.printer.layer_choices_mm.front();
  if (const auto rotate = a.value("--rotate")) {
    const auto rotation = rotation_from_name(*rotate);
    if (!rotation) throw UsageError("--rotate " + *rotate + ": must be none, quarter or free");
    c.options.rotation = *rotation;
  }
  if (const auto step = a.value("--rotate-step-deg")) {
    if (c.options.rotation != PackOptions::Rotation::free)
      throw UsageError("--rotate-step-deg " + *step + ": only with --rotate free");
    const double deg = Arguments::to_number(*step, "--rotate-step-deg");
    // The range (a divisor of 90) is the packer's to check; a fraction is not even a step.
    if (deg != std::floor(deg) || std::abs(deg) > 360)
      throw UsageError("--rotate-step-deg " + *step + ": must be a whole number of degrees");
    c.options.free_step_deg = static_cast<int>(deg);
  }
  c.threads = a.value("--threads");
  c.quiet = a.flag("--quiet");
  c.inputs = a.positionals();
  if (c.inputs.empty()) throw UsageError("pack needs at least one PART file");
  if (!out) throw UsageError("pack needs -o BUILD.wrl or BUILD.3mf");
  c.output = *out;
  const auto format = output_format_of(c.output);
  if (format != OutputFormat::vrml && format != OutputFormat::threemf)
    throw UsageError("-o " + *out + ": the build must end in .wrl or .3mf");
  // Refused before anything is read: a layer the printer cannot print.
  (void)estimate_print(1.0, *c.layer_mm, c.options.printer);
  return c;
}

}  // namespace

int run_pack(Args args) {
  const PackCommand c = pack_command(args);
  CliRun run(c.quiet, c.threads);
  std::vector<PackInput> inputs;
  for (const std::string& input : c.inputs) inputs.push_back({input, input});
  const std::vector<PackPart> parts = read_pack_parts(inputs, run.control());
  PackOutputs outputs;
  outputs.build = c.output;
  outputs.top_picture = c.top_picture;
  outputs.front_picture = c.side_picture;
  if (c.report) outputs.report = *c.report;
  PackBuildResult packed;
  try {
    packed = pack_build(parts, c.options, *c.layer_mm, outputs, run.control());
  } catch (const IoError& e) {
    // A file that cannot be written is not bad input: the exit code says "other".
    throw std::runtime_error(e.what());
  }
  const nlohmann::json& report = packed.report;
  run.display().close();

  if (!c.quiet) {
    if (packed.packing.builds.size() > 1)
      std::printf("the %zu parts need %zu builds\n", parts.size(), packed.packing.builds.size());
    for (const nlohmann::json& b : report["builds"]) {
      std::printf(
          "wrote %s: %zu parts, %.1f mm high, %ld layers, about %.0f min to print (+%.0f min "
          "drying), packing density %.1f %%\n",
          b["file"].get<std::string>().c_str(), b["parts"].size(), b["height_mm"].get<double>(),
          b["layers"].get<long>(), b["print_minutes"]["nominal"].get<double>(),
          b["drying_minutes"].get<double>(), 100 * b["packing_density"].get<double>());
    }
    if (c.report) std::printf("report: %s\n", c.report->c_str());
  }
  return to_int(ExitCode::ok);
}

}  // namespace countershade::cli
