#include "engine/pipeline/enhance.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <numeric>
#include <optional>

#include <tbb/task_arena.h>

#include "engine/ao/ambient_occlusion.h"
#include "engine/ao/ray_scene.h"
#include "engine/base/errors.h"
#include "engine/base/version.h"
#include "engine/io/mesh_writer.h"
#include "engine/numerical/scattering.h"
#include "engine/shading/counter_shading.h"
#include "engine/shading/detail_score.h"

namespace countershade {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

/// Seconds spent per stage, in the order the stages ran.
class StageTimer {
 public:
  template <typename F>
  auto run(Stage stage, F&& work) {
    const auto start = Clock::now();
    auto finish = [&] {
      seconds_[std::string(stage_name(stage))] =
          std::chrono::duration<double>(Clock::now() - start).count();
    };
    if constexpr (std::is_void_v<decltype(work())>) {
      work();
      finish();
    } else {
      auto value = work();
      finish();
      return value;
    }
  }
  json to_json() const { return seconds_; }
  void add(const std::string& name, double seconds) { seconds_[name] = seconds; }

 private:
  json seconds_ = json::object();
};

json field_statistics(std::span<const float> values) {
  if (values.empty()) return json::object();
  std::vector<float> sorted(values.begin(), values.end());
  std::sort(sorted.begin(), sorted.end());
  const auto at = [&](double q) {
    return sorted[static_cast<std::size_t>(
        std::lround(q * static_cast<double>(sorted.size() - 1)))];
  };
  const double mean =
      std::accumulate(sorted.begin(), sorted.end(), 0.0) / static_cast<double>(sorted.size());
  return {{"mean", mean},      {"min", sorted.front()}, {"p05", at(0.05)},
          {"median", at(0.5)}, {"p95", at(0.95)},       {"max", sorted.back()}};
}

json estimate_json(const PrintEstimate& e, const PartMeasures& m, const Placement& p) {
  const Vec3d size = p.box_mm.size();
  return {{"size_mm", {{"x", size.x}, {"y", size.y}, {"z", size.z}}},
          {"scale_mm_per_unit", p.scale},
          {"shrunk_to_fit", p.shrunk_to_fit},
          {"rotation", p.rotation},
          {"layer_mm", e.layer_mm},
          {"layers", e.layers},
          {"print_minutes",
           {{"nominal", e.minutes_nominal},
            {"fastest", e.minutes_fastest},
            {"slowest", e.minutes_slowest}}},
          {"drying_minutes", e.drying_minutes},
          {"volume_cm3", m.volume_cm3},
          {"area_mm2", m.area_mm2},
          {"closed", m.closed}};
}

Result run_pipeline(ReadResult input, const Params& params, const RunControl& control,
                    json source) {
  validate(params);
  StageTimer timer;
  Result result;
  result.params = params;
  if (params.base_color_from_scan && !input.mesh.has_colors())
    throw ParamError("base_color", "\"scan\" needs per-vertex colours, and this mesh has none");

  PreparedMesh prepared = timer.run(Stage::prepare, [&] {
    control.checkpoint();
    return prepare_mesh(std::move(input.mesh), control);
  });
  control.checkpoint();

  // Size and place in millimetres; normals turn with the part.
  timer.run(Stage::size, [&] {
    result.placement = place_for_print(prepared.mesh.positions, params.size_request());
    for (auto& p : prepared.mesh.positions) p = result.placement.apply(p);
    for (auto& n : prepared.normals) n = result.placement.apply_to_normal(n);
  });
  control.checkpoint();

  const auto scene_start = Clock::now();
  const RayScene scene(shared_ray_device(), prepared.mesh.positions, prepared.mesh.triangles);
  timer.add("ray_scene", std::chrono::duration<double>(Clock::now() - scene_start).count());
  const auto ao_start = Clock::now();
  result.ao = timer.run(Stage::ambient_occlusion, [&] {
    return ambient_occlusion(scene, prepared.mesh.positions, prepared.normals, params.ao_options(),
                             control);
  });
  const double ao_seconds = std::chrono::duration<double>(Clock::now() - ao_start).count();

  // The heat solver is built once and serves both the scattering stage and the detail score.
  std::optional<HeatDiffusion> heat;
  result.blurred = timer.run(Stage::scattering, [&] {
    if (params.scattering.model != ScatteringOptions::Model::heat)
      return simulate_scattering(prepared.mesh, prepared.adjacency, result.ao, params.scattering,
                                 control);
    heat.emplace(prepared.mesh, prepared.adjacency);
    return heat->blur(result.ao, params.scattering.radius_mm, control);
  });

  const CounterShade shade = timer.run(Stage::shading, [&] {
    ShadingOptions options;
    options.strength = params.strength;
    options.amplitude = params.amplitude;
    options.base_color = params.base_color;
    if (params.base_color_from_scan) options.base_colors = prepared.mesh.colors;
    return counter_shade(result.ao, result.blurred, options);
  });
  result.difference = shade.difference;
  result.colors = shade.colors;

  // The score's own blurs must not report as a second scattering stage: keep only the stop.
  RunControl quiet_control;
  quiet_control.stop = control.stop;
  quiet_control.threads = control.threads;
  const auto score_start = Clock::now();
  const DetailScore score =
      detail_score(prepared.mesh, result.ao, result.blurred, result.colors, params.scattering,
                   quiet_control, heat ? &*heat : nullptr,
                   params.base_color_from_scan ? std::span<const Color3f>(prepared.mesh.colors)
                                               : std::span<const Color3f>());
  timer.add("detail_score", std::chrono::duration<double>(Clock::now() - score_start).count());

  result.estimate = estimate_print(result.placement.box_mm.size().z, params.layer_mm);
  result.measures = measure_part(prepared.mesh);
  result.prepare_report = prepared.report;
  result.source_vertex = std::move(prepared.source_vertex);
  result.mesh_mm = std::move(prepared.mesh);

  const double rays_cast = static_cast<double>(result.ao.size()) * params.rays;
  json& report = result.report;
  report["engine"] = {{"name", "countershade"}, {"version", kVersion}};
  report["input"] = std::move(source);
  report["input"]["polygons_read"] = input.stats.polygons_read;
  report["input"]["triangles_read"] = input.stats.triangles_produced;
  report["input"]["vertices_welded"] = input.stats.vertices_welded;
  report["input"]["had_colors"] = input.stats.had_colors;
  report["mesh"] = prepare_report_json(result.prepare_report);
  report["mesh"]["vertices"] = result.mesh_mm.vertex_count();
  report["mesh"]["triangles"] = result.mesh_mm.triangle_count();
  report["params"] = params_to_json(params);
  report["estimate"] = estimate_json(result.estimate, result.measures, result.placement);
  report["ambient_occlusion"] = field_statistics(result.ao);
  report["ambient_occlusion"]["rays_cast"] = rays_cast;
  report["ambient_occlusion"]["rays_per_second"] = ao_seconds > 0 ? rays_cast / ao_seconds : 0.0;
  report["shading"] = {{"amplitude", shading_amplitude_name(params.amplitude)},
                       {"normaliser", shade.normaliser},
                       {"clamped_vertices", shade.clamped_vertices},
                       {"clipped_fraction", shade.clipped_fraction},
                       {"difference", field_statistics(result.difference)}};
  report["detail_score"] = {{"plain", score.plain}, {"enhanced", score.enhanced}};
  report["seconds"] = timer.to_json();
  return result;
}

/// Runs work inside an arena of the requested size, so a job's threads are bounded.
template <typename F>
Result in_arena(const RunControl& control, F&& work) {
  if (control.threads <= 0) return work();
  tbb::task_arena arena(control.threads);
  Result result;
  arena.execute([&] { result = work(); });
  return result;
}

}  // namespace

nlohmann::json prepare_report_json(const PrepareReport& r) {
  return {{"input_vertices", r.input_vertices},
          {"input_triangles", r.input_triangles},
          {"degenerate_faces_removed", r.degenerate_faces_removed},
          {"duplicate_faces_removed", r.duplicate_faces_removed},
          {"unreferenced_vertices_removed", r.unreferenced_vertices_removed},
          {"non_manifold_faces", r.non_manifold_faces},
          {"boundary_edges", r.boundary_edges},
          {"non_manifold_edges", r.non_manifold_edges},
          {"connected_components", r.connected_components}};
}

Result enhance(TriangleMesh mesh, const Params& params, const RunControl& control) {
  return in_arena(control, [&] {
    ReadResult input;
    input.stats.polygons_read = mesh.triangle_count();
    input.stats.triangles_produced = mesh.triangle_count();
    input.stats.had_colors = mesh.has_colors();
    input.mesh = std::move(mesh);
    const auto start = Clock::now();
    Result result = run_pipeline(std::move(input), params, control,
                                 json{{"file", nullptr}, {"format", nullptr}});
    result.report["seconds"]["total"] = std::chrono::duration<double>(Clock::now() - start).count();
    return result;
  });
}

Result enhance_file(const std::filesystem::path& input, const Params& params,
                    const RunControl& control) {
  return in_arena(control, [&] {
    validate(params);  // refuse bad parameters before reading a big file
    const auto start = Clock::now();
    ReadResult read = read_mesh(input, control);
    const double read_seconds = std::chrono::duration<double>(Clock::now() - start).count();
    json source{{"file", input.filename().string()},
                {"format", format_name(read.stats.format)},
                {"vertices", read.mesh.vertex_count()},
                {"triangles", read.mesh.triangle_count()}};
    Result result = run_pipeline(std::move(read), params, control, std::move(source));
    result.report["seconds"]["read"] = read_seconds;
    result.report["seconds"]["total"] = std::chrono::duration<double>(Clock::now() - start).count();
    return result;
  });
}

void write_result(const std::filesystem::path& output, const Result& result) {
  auto ext = output.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  if (ext == ".wrl") {
    write_vrml(output, result.mesh_mm, result.colors);
  } else if (ext == ".ply") {
    write_ply(output, result.mesh_mm, result.colors);
  } else {
    throw ParamError("output", "unsupported output format '" + ext + "' (use .wrl or .ply)");
  }
}

void write_fields(const std::filesystem::path& output, const Result& result) {
  const NamedField fields[] = {
      {"ao", result.ao}, {"blurred", result.blurred}, {"difference", result.difference}};
  write_ply(output, result.mesh_mm, result.colors, fields);
}

}  // namespace countershade
