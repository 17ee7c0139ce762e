// `countershade info`: what a scan holds, how big it prints and how long it takes.
#include <cstdio>

#include <nlohmann/json.hpp>

#include "cli/arguments.h"
#include "cli/commands.h"
#include "engine/base/errors.h"
#include "engine/geometry/prepare.h"
#include "engine/geometry/print_estimate.h"
#include "engine/geometry/print_size.h"
#include "engine/io/mesh_reader.h"
#include "engine/pipeline/enhance.h"

namespace countershade::cli {

int run_info(Args args) {
  Arguments a(args);
  SizeRequest request;
  if (auto h = a.value("--height-mm")) request.height_mm = Arguments::to_number(*h, "--height-mm");
  double layer_mm = 0.102;
  if (auto l = a.value("--layer-mm")) layer_mm = Arguments::to_number(*l, "--layer-mm");
  const bool as_json = a.flag("--json");
  const auto inputs = a.positionals();
  if (inputs.size() != 1) throw UsageError("info takes exactly one INPUT mesh");

  ReadResult read = read_mesh(inputs[0]);
  const BoundingBox input_box = bounding_box(read.mesh.positions);
  const PreparedMesh prepared = prepare_mesh(std::move(read.mesh));
  const PrepareReport& r = prepared.report;

  nlohmann::json info{{"file", inputs[0]},
                      {"format", format_name(read.stats.format)},
                      {"vertices", prepared.mesh.vertex_count()},
                      {"triangles", prepared.mesh.triangle_count()},
                      {"cleaning", prepare_report_json(r)},
                      {"has_colors", read.stats.had_colors},
                      {"bounding_box_input_units",
                       {{"min", {input_box.min.x, input_box.min.y, input_box.min.z}},
                        {"max", {input_box.max.x, input_box.max.y, input_box.max.z}}}}};

  int code = 0;
  std::string fit_message;
  try {
    const Placement placement = place_for_print(prepared.mesh.positions, request);
    const Vec3d size = placement.box_mm.size();
    const PrintEstimate e = estimate_print(size.z, layer_mm);
    info["print"] = {{"size_mm", {size.x, size.y, size.z}},
                     {"scale_mm_per_unit", placement.scale},
                     {"shrunk_to_fit", placement.shrunk_to_fit},
                     {"fits", true},
                     {"layer_mm", e.layer_mm},
                     {"layers", e.layers},
                     {"print_minutes",
                      {{"nominal", e.minutes_nominal},
                       {"fastest", e.minutes_fastest},
                       {"slowest", e.minutes_slowest}}},
                     {"drying_minutes", e.drying_minutes}};
  } catch (const DoesNotFitError& e) {
    info["print"] = {{"fits", false},
                     {"error", e.what()},
                     {"axis", std::string(1, e.axis())},
                     {"excess_mm", e.excess_mm()}};
    fit_message = e.what();
    code = 4;
  }

  if (as_json) {
    std::printf("%s\n", info.dump(2).c_str());
    return code;
  }
  std::printf("%s: %s, %zu vertices, %zu triangles", inputs[0].c_str(),
              info["format"].get<std::string>().c_str(), prepared.mesh.vertex_count(),
              prepared.mesh.triangle_count());
  std::printf("%s\n", read.stats.had_colors ? ", with vertex colours" : "");
  std::printf(
      "  cleaned: %zu degenerate and %zu duplicate faces, %zu unreferenced vertices removed; "
      "%zu non-manifold faces kept, %zu boundary edges\n",
      r.degenerate_faces_removed, r.duplicate_faces_removed, r.unreferenced_vertices_removed,
      r.non_manifold_faces, r.boundary_edges);
  const Vec3d in = input_box.size();
  std::printf("  size in file units: %g x %g x %g\n", in.x, in.y, in.z);
  if (code == 0) {
    const auto& p = info["print"];
    std::printf(
        "  printed: %.1f x %.1f x %.1f mm (%.4g mm per unit)%s, fits the Z450 (203 x 254 x 204 "
        "mm)\n",
        p["size_mm"][0].get<double>(), p["size_mm"][1].get<double>(), p["size_mm"][2].get<double>(),
        p["scale_mm_per_unit"].get<double>(),
        p["shrunk_to_fit"].get<bool>() ? ", shrunk to fit" : "");
    std::printf(
        "  %ld layers of %.3f mm, about %.0f min to print (%.0f to %.0f), then %.0f min drying\n",
        p["layers"].get<long>(), layer_mm, p["print_minutes"]["nominal"].get<double>(),
        p["print_minutes"]["fastest"].get<double>(), p["print_minutes"]["slowest"].get<double>(),
        p["drying_minutes"].get<double>());
  } else {
    std::printf("  %s\n", fit_message.c_str());
  }
  return code;
}

}  // namespace countershade::cli
