#pragma once
// The report of one enhance run (report.json): what was read, how it was cleaned, the
// parameters as applied, how the part prints, the occlusion and shading statistics, the detail
// score and the seconds per stage. Typed here; JSON only at the edge, through to_json and
// report_from_json, so that the CLI, the server and the job ticket read the same fields.
//
// The JSON keeps one object per member below, e.g.
//   {"engine": {"name", "version"}, "input": {...}, "mesh": {...}, "params": {...},
//    "estimate": {"size_mm": {"x", "y", "z"}, "layers", ...}, "ambient_occlusion": {...},
//    "shading": {...}, "detail_score": {"plain", "enhanced", "plain_error", "enhanced_error",
//    "band_mm"}, "seconds": {...}, "texture"?: {"images": [{"file", "width", "height",
//    "mm_per_texel"}], "texels_shaded", "texels_clamped", "triangles_skipped",
//    "shading_at": "vertices" | "texels", "seconds", "texels"?: {"texel_mm",
//    "longest_edge_mm", "shading_vertices", "budget_reached", "ao_rays",
//    "ao_rays_per_second"}}, "output"?}

#include <array>
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "engine/base/vec3.h"
#include "engine/geometry/prepare.h"
#include "engine/geometry/print_estimate.h"
#include "engine/geometry/print_size.h"
#include "engine/pipeline/params.h"
#include "engine/shading/counter_shading.h"
#include "engine/shading/detail_score.h"

namespace countershade {

/// The file as read, before cleaning. file, format, vertices and triangles are absent for a
/// mesh handed over in memory (file and format are then null in the JSON, the counts left out).
struct InputSummary {
  std::optional<std::string> file;  // the file name, without its folder
  std::optional<std::string> format;
  std::optional<std::size_t> vertices, triangles;
  std::size_t polygons_read = 0;
  std::size_t triangles_read = 0;  // after triangulation
  std::size_t vertices_welded = 0;
  bool had_colors = false;
};

/// The mesh after cleaning: the counts of prepare_mesh and the size of what is printed.
struct MeshSummary {
  PrepareReport cleaning;
  std::size_t vertices = 0, triangles = 0;
};

/// How big the part prints and how long it takes, from its placement and the printer's
/// estimate. The report's "estimate" and `countershade info`'s "print" are both made from it.
struct PrintSummary {
  Vec3d size_mm;
  double scale_mm_per_unit = 1.0;
  bool shrunk_to_fit = false;
  std::array<std::array<double, 3>, 3> rotation{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};  // row-major
  PrintEstimate estimate;  // estimate.height_mm is size_mm.z
};

PrintSummary summarize_print(const Placement& placement, const PrintEstimate& estimate);

/// Order statistics of a per-vertex field (empty for a field without values).
struct FieldStatistics {
  double mean = 0, min = 0, p05 = 0, median = 0, p95 = 0, max = 0;
};

std::optional<FieldStatistics> field_statistics(std::span<const float> values);

struct OcclusionSummary {
  std::optional<FieldStatistics> accessibility;  // 1 = fully lit
  double rays_cast = 0;
  double rays_per_second = 0;  // 0 when the stage took no measurable time
};

struct ShadingSummary {
  ShadingAmplitude amplitude = ShadingAmplitude::optimised;
  double normaliser = 0;
  std::size_t clamped_vertices = 0;
  double clipped_fraction = 0;
  std::optional<FieldStatistics> difference;  // ao - blurred
};

/// One counter-shaded texture image written beside the print file.
struct TextureImageSummary {
  std::string file;           // the image's name in the input (the output's name is the writer's)
  int width = 0, height = 0;  // texels
  double mm_per_texel = 0;    // at the printed size, sqrt(surface area / UV area in texels)
};

/// A textured run (engine/shading/texture_shading.h, engine/pipeline/texel_stage.h).
struct TextureSummary {
  std::vector<TextureImageSummary> images;
  std::size_t texels_shaded = 0, texels_clamped = 0, triangles_skipped = 0;
  double seconds = 0;  // the factor per shading vertex and the texels shaded with it
  TextureResolution resolution = TextureResolution::vertex;
  // texel resolution only: the edge limit of the shading mesh (mm at the printed size), the
  // longest edge it reached, its vertices, whether the vertex budget stopped it first, and
  // its occlusion rays.
  double texel_mm = 0, longest_edge_mm = 0;
  std::size_t shading_vertices = 0;
  bool budget_reached = false;
  std::size_t ao_rays = 0;
  double ao_rays_per_second = 0;
  std::size_t blur_vertices = 0;  // of the mesh the blur ran on (texel_stage.h)
  // The detail score of this texture output and of the vertex output (the vertex path's gain
  // interpolated), both at the shading points against the occlusion traced there
  // (texture_detail_score), when the run scored them.
  std::optional<DetailScore> detail_score, vertex_detail_score;
  double detail_score_seconds = 0;
};

/// Wall-clock seconds per stage. read is absent for a mesh handed over in memory.
struct StageSeconds {
  std::optional<double> read;
  double prepare = 0, size = 0, ray_scene = 0, ambient_occlusion = 0, scattering = 0, shading = 0,
         detail_score = 0;
  double total = 0;
};

struct EnhanceReport {
  std::string engine_name = "countershade";
  std::string engine_version;
  InputSummary input;
  MeshSummary mesh;
  Params params;  // as applied
  PrintSummary estimate;
  PartMeasures part;  // written into "estimate" beside the print figures
  OcclusionSummary ambient_occlusion;
  ShadingSummary shading;
  DetailScore detail_score;  // how much fine detail a print shows, plain and enhanced
  StageSeconds seconds;
  std::optional<TextureSummary> texture;  // textured input only
  std::optional<std::string> output;      // the print file's name, when the CLI wrote one
};

struct Result;

/// The report of a finished run: its result, the input as read, the shading and detail figures
/// the result does not keep, and the seconds per stage (read and total may still be added).
EnhanceReport make_report(const Result& result, InputSummary input, const CounterShade& shade,
                          const DetailScore& score, const StageSeconds& seconds);

nlohmann::json to_json(const EnhanceReport& report);
/// Parses a report written by to_json. Throws ReportError naming the first missing or
/// mistyped member ("report: estimate.layers: expected a number"); parameters that
/// params_from_json refuses are reported the same way, under "params.".
EnhanceReport report_from_json(const nlohmann::json& json);

/// The print figures that the report's "estimate" and `countershade info`'s "print" share:
/// scale, shrunk_to_fit, layer_mm, layers, print_minutes and drying_minutes.
nlohmann::json print_figures_json(const PrintSummary& summary);

/// The cleaning counts as they appear in reports (`mesh` in the report, `cleaning` in
/// `countershade info`).
nlohmann::json prepare_report_json(const PrepareReport& report);

}  // namespace countershade
