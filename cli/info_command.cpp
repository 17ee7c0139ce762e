// `countershade info`: what a scan holds, how big it prints and how long it takes.
#include <cstdio>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "cli/arguments.h"
#include "cli/commands.h"
#include "cli/exit_code.h"
#include "cli/params_flags.h"
#include "engine/base/errors.h"
#include "engine/geometry/prepare.h"
#include "engine/geometry/print_estimate.h"
#include "engine/geometry/print_size.h"
#include "engine/io/mesh_reader.h"
#include "engine/pipeline/enhance_report.h"
#include "engine/pipeline/params.h"

namespace countershade::cli {
namespace {

struct InfoOptions {
  std::string input;
  SizeRequest request;
  PrinterProfile printer = default_profile();
  double layer_mm = default_profile().layer_choices_mm.front();
  bool as_json = false;
};

InfoOptions info_options(Args args) {
  Arguments a(args);
  InfoOptions o;
  // Sized by enhance's own flags and schema, so info tells what enhance will print.
  nlohmann::json sizing = nlohmann::json::object();
  sizing_json_from(a, sizing);
  const Params params = params_from_json(sizing);
  o.request = params.size_request();
  o.printer = params.printer;
  o.layer_mm = params.layer_mm;
  o.as_json = a.flag("--json");
  const auto inputs = a.positionals();
  if (inputs.size() != 1) throw UsageError("info takes exactly one INPUT mesh");
  o.input = inputs[0];
  return o;
}

/// The scan as read and cleaned, and how it prints: a summary, or why it does not fit.
struct Scan {
  MeshFormat format;
  bool had_colors = false;
  BoundingBox input_box;
  PreparedMesh prepared;
  std::optional<PrintSummary> print;
  std::optional<DoesNotFitError> does_not_fit;
};

Scan scan(const InfoOptions& o) {
  ReadResult read = read_mesh(o.input);
  Scan s{read.stats.format,
         read.stats.had_colors,
         bounding_box(read.mesh.positions),
         prepare_mesh(std::move(read.mesh)),
         std::nullopt,
         std::nullopt};
  try {
    const Placement placement =
        place_for_print(s.prepared.mesh.positions, o.request, o.printer.volume);
    s.print = summarize_print(placement,
                              estimate_print(placement.box_mm.size().z, o.layer_mm, o.printer));
  } catch (const DoesNotFitError& e) {
    s.does_not_fit = e;
  }
  return s;
}

/// `info --json`'s "print": the part's size as an array and no placement beyond the scale.
nlohmann::json print_json(const PrintSummary& s) {
  nlohmann::json j = print_figures_json(s);
  j["size_mm"] = {s.size_mm.x, s.size_mm.y, s.size_mm.z};
  j["fits"] = true;
  return j;
}

nlohmann::json info_json(const InfoOptions& o, const Scan& s) {
  const BoundingBox& box = s.input_box;
  nlohmann::json info{
      {"file", o.input},
      {"format", format_name(s.format)},
      {"vertices", s.prepared.mesh.vertex_count()},
      {"triangles", s.prepared.mesh.triangle_count()},
      {"cleaning", prepare_report_json(s.prepared.report)},
      {"has_colors", s.had_colors},
      {"bounding_box_input_units",
       {{"min", {box.min.x, box.min.y, box.min.z}}, {"max", {box.max.x, box.max.y, box.max.z}}}}};
  if (s.print) {
    info["print"] = print_json(*s.print);
    info["print"]["printer_model"] = o.printer.name;
  } else {
    const DoesNotFitError& e = *s.does_not_fit;
    info["print"] = {{"fits", false},
                     {"error", e.what()},
                     {"axis", std::string(1, e.axis())},
                     {"excess_mm", e.excess_mm()}};
  }
  return info;
}

void print_text(const InfoOptions& o, const Scan& s) {
  const PrepareReport& r = s.prepared.report;
  std::printf("%s: %s, %zu vertices, %zu triangles", o.input.c_str(),
              std::string(format_name(s.format)).c_str(), s.prepared.mesh.vertex_count(),
              s.prepared.mesh.triangle_count());
  std::printf("%s\n", s.had_colors ? ", with vertex colours" : "");
  std::printf(
      "  cleaned: %zu degenerate and %zu duplicate faces, %zu unreferenced vertices removed; "
      "%zu non-manifold faces kept, %zu boundary edges\n",
      r.degenerate_faces_removed, r.duplicate_faces_removed, r.unreferenced_vertices_removed,
      r.non_manifold_faces, r.boundary_edges);
  const Vec3d in = s.input_box.size();
  std::printf("  size in file units: %g x %g x %g\n", in.x, in.y, in.z);
  if (!s.print) {
    std::printf("  %s\n", s.does_not_fit->what());
    return;
  }
  const PrintSummary& p = *s.print;
  const PrintEstimate& e = p.estimate;
  const BuildVolume& v = o.printer.volume;
  const std::string& printer =
      o.printer.description.empty() ? o.printer.name : o.printer.description;
  std::printf(
      "  printed: %.1f x %.1f x %.1f mm (%.4g mm per unit)%s, fits the %s (%g x %g x %g mm)\n",
      p.size_mm.x, p.size_mm.y, p.size_mm.z, p.scale_mm_per_unit,
      p.shrunk_to_fit ? ", shrunk to fit" : "", printer.c_str(), v.x_mm, v.y_mm, v.z_mm);
  std::printf(
      "  %ld layers of %.3f mm, about %.0f min to print (%.0f to %.0f), then %.0f min drying or "
      "cooling\n",
      e.layers, e.layer_mm, e.minutes_nominal, e.minutes_fastest, e.minutes_slowest,
      e.drying_minutes);
}

}  // namespace

int run_info(Args args) {
  const InfoOptions options = info_options(args);
  const Scan s = scan(options);
  if (options.as_json) {
    std::printf("%s\n", info_json(options, s).dump(2).c_str());
  } else {
    print_text(options, s);
  }
  return to_int(s.print ? ExitCode::ok : ExitCode::does_not_fit);
}

}  // namespace countershade::cli
