#include "engine/pipeline/enhance.h"

#include <algorithm>
#include <chrono>
#include <optional>
#include <type_traits>

#include <tbb/task_arena.h>

#include "engine/ao/ambient_occlusion.h"
#include "engine/ao/far_side.h"
#include "engine/ao/ray_scene.h"
#include "engine/base/errors.h"
#include "engine/io/mesh_writer.h"
#include "engine/io/png_writer.h"
#include "engine/io/textured_reader.h"
#include "engine/numerical/scattering.h"
#include "engine/pipeline/texel_stage.h"
#include "engine/pipeline/texture_stage.h"
#include "engine/shading/convexity_glow.h"
#include "engine/shading/counter_shading.h"
#include "engine/shading/detail_score.h"
#include "engine/shading/texture_sampling.h"
#include "engine/shading/texture_shading.h"
#include "engine/shading/thin_light.h"

namespace countershade {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

/// Runs one step and stores its wall-clock seconds.
template <typename F>
auto timed(double& seconds, F&& work) {
  const auto start = Clock::now();
  if constexpr (std::is_void_v<std::invoke_result_t<F&>>) {
    work();
    seconds = seconds_since(start);
  } else {
    auto value = work();
    seconds = seconds_since(start);
    return value;
  }
}

void check_params(const Params& params, const TriangleMesh& mesh) {
  validate(params);
  if (params.base_color_from_scan && !mesh.has_colors())
    throw ParamError("base_color", "\"scan\" needs per-vertex colours, and this mesh has none");
}

/// Sizes and places the part in millimetres; normals turn with it.
Placement place(PreparedMesh& prepared, const Params& params) {
  const Placement placement =
      place_for_print(prepared.mesh.positions, params.size_request(), params.printer.volume);
  for (auto& p : prepared.mesh.positions) p = placement.apply(p);
  for (auto& n : prepared.normals) n = placement.apply_to_normal(n);
  return placement;
}

/// The glow's and the score's own blurs must not report as a second scattering stage: they
/// keep only the stop and the thread count.
RunControl without_progress(const RunControl& control) {
  RunControl quiet;
  quiet.stop = control.stop;
  quiet.threads = control.threads;
  return quiet;
}

/// The scattering simulation of ao. The heat solver it builds is kept in `heat`, so that the
/// detail score reuses it.
std::vector<float> scatter(const PreparedMesh& prepared, const std::vector<float>& ao,
                           const Params& params, const RunControl& control,
                           std::optional<HeatDiffusion>& heat) {
  if (params.scattering.model != ScatteringOptions::Model::heat)
    return simulate_scattering(prepared.mesh, prepared.adjacency, ao, params.scattering, control);
  heat.emplace(prepared.mesh, prepared.adjacency);
  return heat->blur(ao, params.scattering.radius_mm, control);
}

/// What the print shows beside the blur: the material's convexity glow. It needs the heat
/// model's radius in millimetres, so the laplacian model has none. The detail score predicts
/// every print with it; the optimised amplitude also corrects it, the paper's mappings do not.
/// Its gain is the slabs' fit times the light's (params.h, glow_gain).
std::vector<float> glow_of(const PreparedMesh& prepared, const Params& params,
                           const RunControl& control, const std::optional<HeatDiffusion>& heat) {
  if (!heat) return {};
  GlowModel model;
  model.gain *= glow_gain(params);
  return convexity_glow(prepared.mesh, prepared.normals, *heat, params.scattering.radius_mm, model,
                        without_progress(control));
}

/// What else the print shows: light through its thin parts, with the glow's radius in mm.
std::vector<float> thin_of(const RayScene& scene, const PreparedMesh& prepared,
                           const Result& result, const Params& params, const RunControl& control,
                           const std::optional<HeatDiffusion>& heat) {
  if (!heat || !params.scattering.thin_light) return {};
  const double radius_mm = params.scattering.radius_mm;
  const std::vector<std::optional<RayHit>> far = far_sides(
      scene, prepared.mesh, prepared.normals, thin_reach_mm(radius_mm), without_progress(control));
  return thin_light(far_side_distances(far), result.blurred,
                    at_far_sides(prepared.mesh, far, result.blurred), radius_mm);
}

ShadingOptions shading_options(const PreparedMesh& prepared, const Params& params) {
  ShadingOptions options;
  options.strength = params.strength;
  options.amplitude = params.amplitude;
  options.base_color = params.base_color;
  if (params.base_color_from_scan) options.base_colors = prepared.mesh.colors;
  return options;
}

/// What the amplitude compares occlusion with: the blur alone for the paper's mappings, the
/// predicted print (blur and glow) for the optimised one.
std::vector<float> print_seen(const Result& result, const Params& params) {
  if (params.amplitude != ShadingAmplitude::optimised) return result.blurred;
  return print_shading(result.blurred, result.glow, result.thin);
}

/// The occlusion the colour restores: all of it for the paper's mappings, the params' share of
/// the difference for the optimised one (params.h, occlusion_share).
std::vector<float> occlusion_restored(const Result& result, const Params& params) {
  if (params.amplitude != ShadingAmplitude::optimised) return result.ao;
  return restored_occlusion(result.ao, result.blurred, occlusion_share(params));
}

CounterShade shade(const PreparedMesh& prepared, const Result& result, const Params& params) {
  return counter_shade(occlusion_restored(result, params), print_seen(result, params),
                       shading_options(prepared, params));
}

/// The texture counter-shaded at the resolution params.texture asks for: the shading factor
/// of the vertex path interpolated to the texels, or computed at shading points texel_mm
/// apart (never finer than the texture's own texels) from occlusion traced there.
TextureStage texture_step(const TexturedMesh& input, const PreparedMesh& prepared,
                          const RayScene& scene, const Result& result, const Params& params,
                          const RunControl& control, const std::optional<HeatDiffusion>& heat) {
  TexturedMesh placed = place_texture(input, prepared.mesh, prepared.source_vertex);
  const ShadingOptions options = shading_options(prepared, params);
  if (params.texture.resolution == TextureResolution::vertex) {
    if (control.on_progress) control.on_progress(Stage::texture, 0.0);
    TextureStage stage = shade_texture(
        std::move(placed),
        shading_gain(occlusion_restored(result, params), print_seen(result, params), options),
        control);
    if (control.on_progress) control.on_progress(Stage::texture, 1.0);
    return stage;
  }
  // The texel stage reports Stage::texture itself; the vertex path's blur it calls is a second
  // pass of a stage the run has reported already: it keeps the stop and the thread count.
  const RunControl quiet = without_progress(control);
  TexelShadingInputs in;
  in.mesh_mm = &placed;
  in.normals = prepared.normals;
  in.scene = &scene;
  in.ao = params.ao_options();
  in.vertex_ao = result.ao;
  in.blur = [&](std::span<const float> field) {
    if (heat) return heat->blur(field, params.scattering.radius_mm, quiet);
    return simulate_scattering(prepared.mesh, prepared.adjacency, field, params.scattering, quiet);
  };
  in.blur_radius_mm = heat ? params.scattering.radius_mm : 0.0;
  in.glow = result.glow;
  in.thin = result.thin;
  in.print_with_glow = params.amplitude == ShadingAmplitude::optimised;
  in.occlusion_share = in.print_with_glow ? occlusion_share(params) : 1.0;
  in.shading = options;
  in.texel_mm = std::max(params.texture.texel_mm, finest_texel_mm(mm_per_texel(placed)));
  // Both outputs scored at the shading points, so that the report says what the texels add.
  const std::vector<float> vertex_gain =
      shading_gain(occlusion_restored(result, params), print_seen(result, params), options);
  in.vertex_gain = vertex_gain;
  TexelShading texels = texel_shading(in, control);
  TextureStage stage = shade_texture(std::move(placed), std::move(texels), control);
  if (control.on_progress) control.on_progress(Stage::texture, 1.0);
  return stage;
}

/// The predicted detail score of a result's colours on `mesh` (the result's placed mesh).
DetailScore score_of(const TriangleMesh& mesh, const Result& result, const RunControl& control,
                     const HeatDiffusion* heat) {
  const std::vector<float> shading = print_shading(result.blurred, result.glow, result.thin);
  DetailScoreInputs inputs;
  inputs.ao = result.ao;
  inputs.shading = shading;
  inputs.colors = result.colors;
  if (result.params.base_color_from_scan) inputs.base_colors = mesh.colors;
  inputs.base_albedo = luminance(result.params.base_color);
  return detail_score(mesh, inputs, control, heat);
}

/// Moves the placed mesh into the result, with its estimate and measures.
void keep_mesh(Result& result, PreparedMesh&& prepared) {
  result.estimate = estimate_print(result.placement.box_mm.size().z, result.params.layer_mm,
                                   result.params.printer);
  result.measures = measure_part(prepared.mesh);
  result.prepare_report = prepared.report;
  result.source_vertex = std::move(prepared.source_vertex);
  result.mesh_mm = std::move(prepared.mesh);
}

Result run_pipeline(ReadResult input, const Params& params, const RunControl& control,
                    InputSummary source, const TexturedMesh* textured = nullptr) {
  check_params(params, input.mesh);
  StageSeconds seconds;
  Result result;
  result.params = params;
  control.checkpoint();
  PreparedMesh prepared =
      timed(seconds.prepare, [&] { return prepare_mesh(std::move(input.mesh), control); });
  control.checkpoint();
  result.placement = timed(seconds.size, [&] { return place(prepared, params); });
  control.checkpoint();
  const RayScene scene = timed(seconds.ray_scene, [&] {
    return RayScene(shared_ray_device(), prepared.mesh.positions, prepared.mesh.triangles);
  });
  Occlusion occlusion = timed(seconds.ambient_occlusion, [&] {
    return trace_occlusion(scene, prepared.mesh.positions, prepared.normals, params.ao_options(),
                           control);
  });
  result.ao = std::move(occlusion.accessibility);
  result.ao_rays_cast = occlusion.rays_cast;
  std::optional<HeatDiffusion> heat;
  result.blurred = timed(seconds.scattering,
                         [&] { return scatter(prepared, result.ao, params, control, heat); });
  const CounterShade shading = timed(seconds.shading, [&] {
    result.glow = glow_of(prepared, params, control, heat);
    result.thin = thin_of(scene, prepared, result, params, control, heat);
    return shade(prepared, result, params);
  });
  result.difference = shading.difference;
  result.colors = shading.colors;
  std::optional<TextureStage> stage;
  double texture_seconds = 0;
  if (textured) {
    stage = timed(texture_seconds, [&] {
      return texture_step(*textured, prepared, scene, result, params, control, heat);
    });
  }
  const DetailScore detail = timed(seconds.detail_score, [&] {
    return score_of(prepared.mesh, result, without_progress(control), heat ? &*heat : nullptr);
  });
  keep_mesh(result, std::move(prepared));
  std::optional<TextureSummary> texture;
  if (stage) {
    result.textured_mm = std::move(stage->mesh_mm);
    result.scan_images = textured->images;
    texture = std::move(stage->summary);
    texture->seconds = texture_seconds;
  }
  result.report = make_report(result, std::move(source), shading, detail, seconds);
  result.report.texture = std::move(texture);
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

InputSummary summarize_input(const ReadStats& stats) {
  InputSummary in;
  in.polygons_read = stats.polygons_read;
  in.triangles_read = stats.triangles_produced;
  in.vertices_welded = stats.vertices_welded;
  in.had_colors = stats.had_colors;
  return in;
}

/// A textured scan's mesh with the scan's colours at the vertices: the base colour of the
/// per-vertex shading (its report, the detail score and materials without an image). The
/// scan's colours become the base colour unless params set one.
ReadResult with_scan_colors(const TexturedMesh& textured, std::size_t polygons_read,
                            const Params& params, Params& applied) {
  ReadResult read;
  read.mesh = textured.mesh;
  read.mesh.colors = vertex_colors_from_texture(textured);
  read.stats.polygons_read = polygons_read;
  read.stats.triangles_produced = read.mesh.triangle_count();
  read.stats.had_colors = true;
  if (!params.base_color_given) applied.base_color_from_scan = true;
  return read;
}

}  // namespace

Result enhance(const TexturedMesh& textured, const Params& params, const RunControl& control) {
  return in_arena(control, [&] {
    validate(params);
    const auto start = Clock::now();
    Params applied = params;
    ReadResult read = with_scan_colors(textured, textured.mesh.triangle_count(), params, applied);
    InputSummary source = summarize_input(read.stats);
    const bool shade_texture = applied.base_color_from_scan;
    Result result = run_pipeline(std::move(read), applied, control, std::move(source),
                                 shade_texture ? &textured : nullptr);
    result.report.seconds.total = seconds_since(start);
    return result;
  });
}

Result enhance(TriangleMesh mesh, const Params& params, const RunControl& control) {
  return in_arena(control, [&] {
    const auto start = Clock::now();
    ReadResult input;
    input.stats.polygons_read = mesh.triangle_count();
    input.stats.triangles_produced = mesh.triangle_count();
    input.stats.had_colors = mesh.has_colors();
    input.mesh = std::move(mesh);
    InputSummary source = summarize_input(input.stats);
    Result result = run_pipeline(std::move(input), params, control, std::move(source));
    result.report.seconds.total = seconds_since(start);
    return result;
  });
}

Result enhance_file(const std::filesystem::path& input, const Params& params,
                    const RunControl& control) {
  return in_arena(control, [&] {
    validate(params);  // refuse bad parameters before reading a big file
    const auto start = Clock::now();
    std::optional<TexturedRead> textured;
    ReadResult read;
    std::string format;
    Params applied = params;
    if (has_texture_references(input)) {
      textured = read_textured_mesh(input, control);
      format = textured->format;
      read = with_scan_colors(textured->textured, textured->polygons_read, params, applied);
    } else {
      read = read_mesh(input, control);
      format = std::string(format_name(read.stats.format));
    }
    const double read_seconds = seconds_since(start);
    InputSummary source = summarize_input(read.stats);
    source.file = input.filename().string();
    source.format = format;
    source.vertices = read.mesh.vertex_count();
    source.triangles = read.mesh.triangle_count();
    // An explicit base colour (a flat grey) asks for vertex colours, not the scan's texture.
    const bool shade_texture = textured && applied.base_color_from_scan;
    Result result = run_pipeline(std::move(read), applied, control, std::move(source),
                                 shade_texture ? &textured->textured : nullptr);
    result.report.seconds.read = read_seconds;
    result.report.seconds.total = seconds_since(start);
    return result;
  });
}

namespace {

/// The PNGs first, so that the VRML never names an image that is not there yet.
void write_textured_result(const std::filesystem::path& output, const TexturedMesh& textured,
                           std::span<const Color3f> colors) {
  const std::vector<std::filesystem::path> files = texture_files(output, textured.images.size());
  std::vector<std::string> urls;
  for (std::size_t i = 0; i < files.size(); ++i) {
    write_png(files[i], textured.images[i].pixels);
    urls.push_back(files[i].filename().string());
  }
  write_textured_vrml(output, textured, urls, colors);
}

/// Vertex colours baked from the counter-shaded texture, as the texture's own 8-bit codes.
std::vector<Color3f> baked_colors(const TexturedMesh& textured) {
  std::vector<Image> images;
  for (const TextureImage& image : textured.images) images.push_back(image.pixels);
  return vertex_colors_from_texture(textured, images, SampledValues::encoded);
}

}  // namespace

void write_result(const std::filesystem::path& output, const Result& result, OutputFormat format) {
  const auto& textured = result.textured_mm;
  switch (format) {
    case OutputFormat::vrml:
      if (textured) return write_textured_result(output, *textured, result.colors);
      return write_vrml(output, result.mesh_mm, result.colors);
    case OutputFormat::ply:
      return write_ply(output, result.mesh_mm, textured ? baked_colors(*textured) : result.colors);
    case OutputFormat::threemf:
      if (textured) return write_textured_3mf(output, *textured, result.colors);
      return write_3mf(output, result.mesh_mm, result.colors);
    case OutputFormat::obj:
      return write_obj(output, result.mesh_mm, textured ? baked_colors(*textured) : result.colors);
  }
}

void write_result(const std::filesystem::path& output, const Result& result) {
  write_result(output, result, resolve_output_format(output, std::nullopt));
}

void write_fields(const std::filesystem::path& output, const Result& result) {
  std::vector<NamedField> fields{
      {"ao", result.ao}, {"blurred", result.blurred}, {"difference", result.difference}};
  if (!result.glow.empty()) fields.push_back({"glow", result.glow});
  if (!result.thin.empty()) fields.push_back({"thin", result.thin});
  write_ply(output, result.mesh_mm, result.colors, fields);
}

DetailScore detail_score(const Result& result, const RunControl& control,
                         const HeatDiffusion* heat) {
  return score_of(result.mesh_mm, result, control, heat);
}

}  // namespace countershade
