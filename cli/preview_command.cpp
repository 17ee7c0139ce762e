// `countershade preview`: counter-shade a scan and render a PNG picture of the print.
#include <cctype>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "cli/arguments.h"
#include "cli/cli_run.h"
#include "cli/commands.h"
#include "cli/exit_code.h"
#include "cli/params_flags.h"
#include "cli/progress_display.h"
#include "engine/base/errors.h"
#include "engine/io/png_writer.h"
#include "engine/pipeline/enhance.h"
#include "engine/preview/preview.h"
#include "engine/shading/detail_score.h"

namespace countershade::cli {
namespace {

using Clock = std::chrono::steady_clock;

bool has_png_extension(const std::filesystem::path& p) {
  auto ext = p.extension().string();
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".png";
}

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

}  // namespace

int run_preview(Args args) {
  Arguments a(args);
  std::optional<std::string> out = a.value("-o");
  if (!out) out = a.value("--output");
  PreviewOptions options;
  options.kind = preview_kind_from_string(a.value("--kind").value_or("enhanced"));
  if (auto v = a.value("--view")) options.view = preview_view_from_string(*v);
  if (auto v = a.value("--size"))
    options.size_px = static_cast<int>(Arguments::to_integer(*v, "--size"));
  const auto threads = a.value("--threads");
  const bool quiet = a.flag("--quiet");
  const bool score = a.flag("--score");
  const Params params = params_from_json(params_json_from(a));
  const auto inputs = a.positionals();
  if (inputs.size() != 1) throw UsageError("preview takes exactly one INPUT mesh");
  if (!out) throw UsageError("preview needs -o FILE.png");
  if (!has_png_extension(*out)) throw UsageError("-o " + *out + ": the output must end in .png");
  if (options.size_px < PreviewOptions::kMinSizePx || options.size_px > PreviewOptions::kMaxSizePx)
    throw UsageError("--size must be " + std::to_string(PreviewOptions::kMinSizePx) + " .. " +
                     std::to_string(PreviewOptions::kMaxSizePx) + " pixels");

  CliRun run(quiet, threads);
  const RunControl& control = run.control();
  ProgressDisplay& display = run.display();
  const Result result = run.enhance(inputs[0], params);
  display.update(Stage::write, 0.0);
  const auto render_start = Clock::now();
  const Image image = render_preview(result, options, control);
  const double render_seconds = seconds_since(render_start);
  try {
    write_png(*out, image);
  } catch (const IoError& e) {
    // Exit code 3 is for unreadable input; a failed write is a plain failure.
    throw std::runtime_error(std::string("cannot write the preview: ") + e.what());
  }
  display.update(Stage::write, 1.0);
  display.close();

  if (!quiet) {
    // A textured scan's preview samples its texture per pixel (engine/preview/preview.h).
    std::printf("wrote %s: %s preview, %d x %d px, rendered in %.3f s%s\n", out->c_str(),
                std::string(preview_kind_name(options.kind)).c_str(), image.width(), image.height(),
                render_seconds, result.textured_mm ? ", from its texture" : "");
  }
  if (score) {
    const DetailScore s = detail_score(result, control);
    std::printf("fine detail visible: %.2f plain -> %.2f enhanced\n", s.plain, s.enhanced);
  }
  return to_int(ExitCode::ok);
}

}  // namespace countershade::cli
