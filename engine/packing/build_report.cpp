#include "engine/packing/build_report.h"

namespace countershade {

nlohmann::json build_report_json(const PackResult& result, const PackOptions& options,
                                 const BuildFiles& files, double layer_mm) {
  using nlohmann::json;
  const PrinterProfile& printer = options.printer;
  const BuildVolume& volume = printer.volume;
  json builds = json::array();
  for (std::size_t b = 0; b < result.builds.size(); ++b) {
    const PackedBuild& build = result.builds[b];
    const PrintEstimate e = estimate_print(build.height_mm, layer_mm, printer);
    json parts = json::array();
    // What the same parts take printed one by one: each its own height, and its own drying.
    long alone_layers = 0;
    double alone_minutes = 0, alone_drying = 0;
    for (const PartPlacement& p : build.placements) {
      const PrintEstimate alone = estimate_print(p.size_mm.z, layer_mm, printer);
      alone_layers += alone.layers;
      alone_minutes += alone.minutes_nominal;
      alone_drying += alone.drying_minutes;
      parts.push_back({{"file", files.part_files.at(p.part)},
                       {"rotation_deg", p.rotation_deg},
                       {"offset_mm", {p.offset_mm.x, p.offset_mm.y, p.offset_mm.z}},
                       {"size_mm", {p.size_mm.x, p.size_mm.y, p.size_mm.z}}});
    }
    const double used_mm3 = volume.x_mm * volume.y_mm * build.height_mm;
    nlohmann::json entry = print_estimate_json(e);
    entry["file"] = files.build_files.at(b);
    entry["parts"] = parts;
    entry["height_mm"] = build.height_mm;
    entry["bed_used_mm"] = {build.bed_x_mm, build.bed_y_mm};
    entry["parts_volume_cm3"] = build.parts_volume_mm3 / 1000.0;
    entry["packing_density"] = used_mm3 > 0 ? build.parts_volume_mm3 / used_mm3 : 0.0;
    entry["one_by_one"] = {{"layers", alone_layers},
                           {"print_minutes", alone_minutes},
                           {"drying_minutes", alone_drying}};
    builds.push_back(std::move(entry));
  }
  // The step between the turns allowed (none: no step, no turn).
  const std::vector<int> turns = allowed_turns_deg(options);
  const nlohmann::json step_deg = turns.size() > 1 ? nlohmann::json(turns[1]) : nullptr;
  return {
      {"printer", printer.name},       {"build_volume_mm", {volume.x_mm, volume.y_mm, volume.z_mm}},
      {"gap_mm", options.gap_mm},      {"voxel_mm", result.voxel_mm},
      {"margin_mm", result.margin_mm}, {"rotate", rotation_name(options.rotation)},
      {"rotate_step_deg", step_deg},   {"builds", builds}};
}

}  // namespace countershade
