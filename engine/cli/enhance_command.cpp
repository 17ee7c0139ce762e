// `countershade enhance`: counter-shade a scan and write the print file.
#include <cstdio>
#include <fstream>

#include <nlohmann/json.hpp>

#include "engine/atomic_file.h"
#include "engine/cli/arguments.h"
#include "engine/cli/commands.h"
#include "engine/cli/progress_display.h"
#include "engine/cli/signal_cancellation.h"
#include "engine/enhance.h"
#include "engine/errors.h"

namespace countershade::cli {
namespace {

using nlohmann::json;

json read_params_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError(path + ": cannot open the parameters file");
  try {
    return json::parse(in);
  } catch (const json::parse_error& e) {
    throw ParamError("params",
                     path + ": not valid JSON at byte " + std::to_string(e.byte) + ": " + e.what());
  }
}

/// Command-line flags override the --params file, key by key. A sizing flag replaces any
/// sizing the file chose, since the three are exclusive.
json params_json_from(Arguments& a) {
  json j = json::object();
  if (auto file = a.value("--params")) j = read_params_file(*file);
  if (!j.is_object()) throw ParamError("params", "the parameters file must hold a JSON object");

  const auto height = a.value("--height-mm");
  const auto scale = a.value("--scale");
  const bool fit = a.flag("--fit");
  if (int(height.has_value()) + int(scale.has_value()) + int(fit) > 1)
    throw UsageError("--height-mm, --scale and --fit are mutually exclusive");
  if (height || scale || fit) {
    j.erase("height_mm");
    j.erase("scale");
    j.erase("fit");
  }
  if (height) j["height_mm"] = Arguments::to_number(*height, "--height-mm");
  if (scale) j["scale"] = Arguments::to_number(*scale, "--scale");
  if (fit) j["fit"] = true;
  if (auto v = a.value("--orient")) j["orient"] = *v;
  if (auto v = a.value("--rays")) j["rays"] = Arguments::to_integer(*v, "--rays");
  if (auto v = a.value("--lighting")) j["lighting"]["model"] = *v;
  if (auto v = a.value("--light-dir")) {
    const Vec3f d = Arguments::to_vector(*v, "--light-dir");
    j["lighting"]["direction"] = {d.x, d.y, d.z};
  }
  if (auto v = a.value("--spread-deg"))
    j["lighting"]["spread_deg"] = Arguments::to_number(*v, "--spread-deg");
  if (auto v = a.value("--sss")) j["scattering"]["model"] = *v;
  if (auto v = a.value("--radius-mm"))
    j["scattering"]["radius_mm"] = Arguments::to_number(*v, "--radius-mm");
  if (auto v = a.value("--iterations"))
    j["scattering"]["iterations"] = Arguments::to_integer(*v, "--iterations");
  if (auto v = a.value("--strength")) j["strength"] = Arguments::to_number(*v, "--strength");
  if (auto v = a.value("--base-color")) {
    if (*v == "scan") {
      j["base_color"] = "scan";
    } else {
      const Color3f c = Arguments::to_color(*v, "--base-color");
      j["base_color"] = {c.r, c.g, c.b};
    }
  }
  if (auto v = a.value("--layer-mm")) j["layer_mm"] = Arguments::to_number(*v, "--layer-mm");
  if (auto v = a.value("--seed")) j["seed"] = Arguments::to_integer(*v, "--seed");
  return j;
}

bool has_output_extension(const std::filesystem::path& p) {
  auto ext = p.extension().string();
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".wrl" || ext == ".ply";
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

  SignalCancellation cancellation;
  ProgressDisplay display(ProgressDisplay::mode_for(stderr, quiet));
  RunControl control;
  control.stop = cancellation.token();
  control.threads = threads ? static_cast<int>(Arguments::to_integer(*threads, "--threads")) : 0;
  if (control.threads < 0) throw UsageError("--threads must be 0 (all) or more");
  control.on_progress = [&display](Stage stage, double fraction) {
    display.update(stage, fraction);
  };

  Result result = [&] {
    try {
      return enhance_file(inputs[0], params, control);
    } catch (...) {
      display.close();
      throw;
    }
  }();
  display.update(Stage::write, 0.0);
  control.checkpoint();
  try {
    write_result(*out, result);
    if (fields_path) write_fields(*fields_path, result);
    if (report_path) {
      result.report["output"] = std::filesystem::path(*out).filename().string();
      write_file_atomically(*report_path, result.report.dump(2) + "\n");
    }
  } catch (const IoError& e) {
    // Exit code 3 is for unreadable input; a failed write is a plain failure.
    throw std::runtime_error(std::string("cannot write the output: ") + e.what());
  }
  display.update(Stage::write, 1.0);
  display.close();

  if (!quiet) {
    const auto& e = result.report["estimate"];
    std::printf(
        "wrote %s: %zu vertices, %zu triangles, %.1f x %.1f x %.1f mm, %ld layers of %.3f mm, "
        "about %.0f min to print (+%.0f min drying)\n",
        out->c_str(), result.mesh_mm.vertex_count(), result.mesh_mm.triangle_count(),
        e["size_mm"]["x"].get<double>(), e["size_mm"]["y"].get<double>(),
        e["size_mm"]["z"].get<double>(), result.estimate.layers, result.estimate.layer_mm,
        result.estimate.minutes_nominal, result.estimate.drying_minutes);
    if (report_path) std::printf("report: %s\n", report_path->c_str());
    if (fields_path) std::printf("fields: %s\n", fields_path->c_str());
  }
  return 0;
}

}  // namespace countershade::cli
