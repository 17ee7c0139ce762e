#include "engine/pipeline/enhance_report.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/base/errors.h"
#include "engine/base/run_control.h"
#include "engine/base/version.h"
#include "engine/pipeline/enhance.h"
#include "engine/shading/detail_score.h"

namespace countershade {
namespace {

using nlohmann::json;

constexpr const char* kStatisticKeys[] = {"mean", "min", "p05", "median", "p95", "max"};

// ---- writing ----------------------------------------------------------------------------

json statistics_json(const std::optional<FieldStatistics>& s) {
  if (!s) return json::object();
  return {{"mean", s->mean},     {"min", s->min}, {"p05", s->p05},
          {"median", s->median}, {"p95", s->p95}, {"max", s->max}};
}

json input_json(const InputSummary& in) {
  json j = {{"file", in.file ? json(*in.file) : json(nullptr)},
            {"format", in.format ? json(*in.format) : json(nullptr)},
            {"polygons_read", in.polygons_read},
            {"triangles_read", in.triangles_read},
            {"vertices_welded", in.vertices_welded},
            {"had_colors", in.had_colors}};
  if (in.vertices) j["vertices"] = *in.vertices;
  if (in.triangles) j["triangles"] = *in.triangles;
  return j;
}

json mesh_json(const MeshSummary& mesh) {
  json j = prepare_report_json(mesh.cleaning);
  j["vertices"] = mesh.vertices;
  j["triangles"] = mesh.triangles;
  return j;
}

json estimate_json(const PrintSummary& s, const PartMeasures& m) {
  json j = print_figures_json(s);
  j["size_mm"] = {{"x", s.size_mm.x}, {"y", s.size_mm.y}, {"z", s.size_mm.z}};
  j["rotation"] = s.rotation;
  j["volume_cm3"] = m.volume_cm3;
  j["area_mm2"] = m.area_mm2;
  j["closed"] = m.closed;
  return j;
}

json occlusion_json(const OcclusionSummary& ao) {
  json j = statistics_json(ao.accessibility);
  j["rays_cast"] = ao.rays_cast;
  j["rays_per_second"] = ao.rays_per_second;
  return j;
}

json shading_json(const ShadingSummary& s) {
  return {{"amplitude", shading_amplitude_name(s.amplitude)},
          {"normaliser", s.normaliser},
          {"clamped_vertices", s.clamped_vertices},
          {"clipped_fraction", s.clipped_fraction},
          {"difference", statistics_json(s.difference)}};
}

json seconds_json(const StageSeconds& s) {
  const auto name = [](Stage stage) { return std::string(stage_name(stage)); };
  json j = {{name(Stage::prepare), s.prepare},
            {name(Stage::size), s.size},
            {"ray_scene", s.ray_scene},
            {name(Stage::ambient_occlusion), s.ambient_occlusion},
            {name(Stage::scattering), s.scattering},
            {name(Stage::shading), s.shading},
            {"detail_score", s.detail_score},
            {"total", s.total}};
  if (s.read) j[name(Stage::read)] = *s.read;
  return j;
}

json score_json(const DetailScore& s) {
  return {{"plain", s.plain},
          {"enhanced", s.enhanced},
          {"plain_error", s.plain_error},
          {"enhanced_error", s.enhanced_error},
          {"band_mm", s.band_mm}};
}

json texture_json(const TextureSummary& t) {
  json images = json::array();
  for (const TextureImageSummary& i : t.images)
    images.push_back({{"file", i.file},
                      {"width", i.width},
                      {"height", i.height},
                      {"mm_per_texel", i.mm_per_texel}});
  json j = {{"images", images},
            {"texels_shaded", t.texels_shaded},
            {"texels_clamped", t.texels_clamped},
            {"triangles_skipped", t.triangles_skipped},
            {"shading_at", t.resolution == TextureResolution::texel ? "texels" : "vertices"},
            {"seconds", t.seconds}};
  if (t.resolution == TextureResolution::texel) {
    j["texels"] = {{"texel_mm", t.texel_mm},
                   {"longest_edge_mm", t.longest_edge_mm},
                   {"shading_vertices", t.shading_vertices},
                   {"budget_reached", t.budget_reached},
                   {"ao_rays", t.ao_rays},
                   {"ao_rays_per_second", t.ao_rays_per_second},
                   {"blur_vertices", t.blur_vertices}};
    if (t.detail_score) j["texels"]["detail_score"] = score_json(*t.detail_score);
    if (t.vertex_detail_score)
      j["texels"]["vertex_detail_score"] = score_json(*t.vertex_detail_score);
    if (t.detail_score) j["texels"]["detail_score_seconds"] = t.detail_score_seconds;
  }
  return j;
}

// ---- reading ----------------------------------------------------------------------------

/// One JSON object of the report being read, with its key path for error messages.
class Members {
 public:
  Members(const json& object, std::string path) : object_(object), path_(std::move(path)) {
    if (!object_.is_object()) throw ReportError(path_, "expected an object");
  }

  bool has(const std::string& key) const { return object_.contains(key); }
  std::string path_of(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
  }

  const json& at(const std::string& key) const {
    const auto it = object_.find(key);
    if (it == object_.end()) throw ReportError(path_of(key), "missing");
    return *it;
  }
  Members object(const std::string& key) const { return Members(at(key), path_of(key)); }

  double number(const std::string& key) const {
    const json& v = at(key);
    if (!v.is_number()) throw ReportError(path_of(key), "expected a number");
    return v.get<double>();
  }
  long integer(const std::string& key) const {
    const json& v = at(key);
    if (!v.is_number_integer()) throw ReportError(path_of(key), "expected an integer");
    return v.get<long>();
  }
  std::size_t count(const std::string& key) const {
    const json& v = at(key);
    if (!v.is_number_unsigned())
      throw ReportError(path_of(key), "expected a count (an integer >= 0)");
    return v.get<std::size_t>();
  }
  bool boolean(const std::string& key) const {
    const json& v = at(key);
    if (!v.is_boolean()) throw ReportError(path_of(key), "expected true or false");
    return v.get<bool>();
  }
  std::string text(const std::string& key) const {
    const json& v = at(key);
    if (!v.is_string()) throw ReportError(path_of(key), "expected a string");
    return v.get<std::string>();
  }
  /// A string that may be null.
  std::optional<std::string> text_or_null(const std::string& key) const {
    if (at(key).is_null()) return std::nullopt;
    return text(key);
  }
  std::optional<std::size_t> optional_count(const std::string& key) const {
    if (!has(key)) return std::nullopt;
    return count(key);
  }

 private:
  const json& object_;
  std::string path_;
};

/// The six statistics, or none of them (a field without values); a partial set is an error.
std::optional<FieldStatistics> statistics_from(const Members& m) {
  if (std::none_of(std::begin(kStatisticKeys), std::end(kStatisticKeys),
                   [&](const char* key) { return m.has(key); }))
    return std::nullopt;
  return FieldStatistics{m.number("mean"),   m.number("min"), m.number("p05"),
                         m.number("median"), m.number("p95"), m.number("max")};
}

InputSummary input_from(const Members& m) {
  InputSummary in;
  in.file = m.text_or_null("file");
  in.format = m.text_or_null("format");
  in.vertices = m.optional_count("vertices");
  in.triangles = m.optional_count("triangles");
  in.polygons_read = m.count("polygons_read");
  in.triangles_read = m.count("triangles_read");
  in.vertices_welded = m.count("vertices_welded");
  in.had_colors = m.boolean("had_colors");
  return in;
}

MeshSummary mesh_from(const Members& m) {
  MeshSummary mesh;
  PrepareReport& r = mesh.cleaning;
  r.input_vertices = m.count("input_vertices");
  r.input_triangles = m.count("input_triangles");
  r.degenerate_faces_removed = m.count("degenerate_faces_removed");
  r.duplicate_faces_removed = m.count("duplicate_faces_removed");
  r.unreferenced_vertices_removed = m.count("unreferenced_vertices_removed");
  r.non_manifold_faces = m.count("non_manifold_faces");
  r.boundary_edges = m.count("boundary_edges");
  r.non_manifold_edges = m.count("non_manifold_edges");
  r.connected_components = m.count("connected_components");
  mesh.vertices = m.count("vertices");
  mesh.triangles = m.count("triangles");
  return mesh;
}

std::array<std::array<double, 3>, 3> rotation_from(const Members& m) {
  const json& rows = m.at("rotation");
  const std::string path = m.path_of("rotation");
  const auto is_triple = [](const json& v) { return v.is_array() && v.size() == 3; };
  if (!is_triple(rows)) throw ReportError(path, "expected 3 rows of 3 numbers");
  std::array<std::array<double, 3>, 3> rotation{};
  for (std::size_t i = 0; i < 3; ++i) {
    if (!is_triple(rows[i])) throw ReportError(path, "expected 3 rows of 3 numbers");
    for (std::size_t k = 0; k < 3; ++k) {
      if (!rows[i][k].is_number()) throw ReportError(path, "expected 3 rows of 3 numbers");
      rotation[i][k] = rows[i][k].get<double>();
    }
  }
  return rotation;
}

void estimate_from(const Members& m, PrintSummary& s, PartMeasures& part) {
  const Members size = m.object("size_mm");
  s.size_mm = Vec3d(size.number("x"), size.number("y"), size.number("z"));
  s.scale_mm_per_unit = m.number("scale_mm_per_unit");
  s.shrunk_to_fit = m.boolean("shrunk_to_fit");
  s.rotation = rotation_from(m);
  PrintEstimate& e = s.estimate;
  e.height_mm = s.size_mm.z;
  e.layer_mm = m.number("layer_mm");
  e.layers = m.integer("layers");
  const Members minutes = m.object("print_minutes");
  e.minutes_nominal = minutes.number("nominal");
  e.minutes_fastest = minutes.number("fastest");
  e.minutes_slowest = minutes.number("slowest");
  e.drying_minutes = m.number("drying_minutes");
  part.volume_cm3 = m.number("volume_cm3");
  part.area_mm2 = m.number("area_mm2");
  part.closed = m.boolean("closed");
}

Params params_from(const Members& m) {
  try {
    return params_from_json(m.at("params"));
  } catch (const ParamError& e) {
    throw ReportError(e.key() == "params" ? "params" : "params." + e.key(), e.what());
  }
}

OcclusionSummary occlusion_from(const Members& m) {
  OcclusionSummary ao;
  ao.accessibility = statistics_from(m);
  ao.rays_cast = m.number("rays_cast");
  ao.rays_per_second = m.number("rays_per_second");
  return ao;
}

ShadingSummary shading_from(const Members& m) {
  ShadingSummary s;
  const std::string amplitude = m.text("amplitude");
  if (amplitude == shading_amplitude_name(ShadingAmplitude::optimised)) {
    s.amplitude = ShadingAmplitude::optimised;
  } else if (amplitude == shading_amplitude_name(ShadingAmplitude::percentile)) {
    s.amplitude = ShadingAmplitude::percentile;
  } else if (amplitude == shading_amplitude_name(ShadingAmplitude::balanced)) {
    s.amplitude = ShadingAmplitude::balanced;
  } else {
    throw ReportError(m.path_of("amplitude"),
                      "expected \"optimised\", \"balanced\" or \"percentile\"");
  }
  s.normaliser = m.number("normaliser");
  s.clamped_vertices = m.count("clamped_vertices");
  s.clipped_fraction = m.number("clipped_fraction");
  s.difference = statistics_from(m.object("difference"));
  return s;
}

StageSeconds seconds_from(const Members& m) {
  const auto name = [](Stage stage) { return std::string(stage_name(stage)); };
  StageSeconds s;
  if (m.has(name(Stage::read))) s.read = m.number(name(Stage::read));
  s.prepare = m.number(name(Stage::prepare));
  s.size = m.number(name(Stage::size));
  s.ray_scene = m.number("ray_scene");
  s.ambient_occlusion = m.number(name(Stage::ambient_occlusion));
  s.scattering = m.number(name(Stage::scattering));
  s.shading = m.number(name(Stage::shading));
  s.detail_score = m.number("detail_score");
  s.total = m.number("total");
  return s;
}

DetailScore score_from(const Members& score) {
  DetailScore s;
  s.plain = score.number("plain");
  s.enhanced = score.number("enhanced");
  // Reports of jobs finished before the predicted errors existed have only the two scores.
  if (score.has("plain_error")) s.plain_error = score.number("plain_error");
  if (score.has("enhanced_error")) s.enhanced_error = score.number("enhanced_error");
  if (score.has("band_mm")) s.band_mm = score.number("band_mm");
  return s;
}

TextureSummary texture_from(const Members& m) {
  TextureSummary t;
  const json& images = m.at("images");
  if (!images.is_array()) throw ReportError(m.path_of("images"), "expected an array");
  for (std::size_t k = 0; k < images.size(); ++k) {
    const Members image(images[k], m.path_of("images") + "[" + std::to_string(k) + "]");
    t.images.push_back({image.text("file"), static_cast<int>(image.integer("width")),
                        static_cast<int>(image.integer("height")), image.number("mm_per_texel")});
  }
  t.texels_shaded = m.count("texels_shaded");
  t.texels_clamped = m.count("texels_clamped");
  t.triangles_skipped = m.count("triangles_skipped");
  t.seconds = m.number("seconds");
  if (m.has("texels")) {
    const Members texels = m.object("texels");
    t.resolution = TextureResolution::texel;
    t.texel_mm = texels.number("texel_mm");
    t.longest_edge_mm = texels.number("longest_edge_mm");
    t.shading_vertices = texels.count("shading_vertices");
    t.budget_reached = texels.boolean("budget_reached");
    t.ao_rays = texels.count("ao_rays");
    t.ao_rays_per_second = texels.number("ao_rays_per_second");
    // Reports from before the blur mesh and the texture's own score have neither.
    if (texels.has("blur_vertices")) t.blur_vertices = texels.count("blur_vertices");
    if (texels.has("detail_score")) t.detail_score = score_from(texels.object("detail_score"));
    if (texels.has("vertex_detail_score"))
      t.vertex_detail_score = score_from(texels.object("vertex_detail_score"));
    if (texels.has("detail_score_seconds"))
      t.detail_score_seconds = texels.number("detail_score_seconds");
  }
  return t;
}

}  // namespace

PrintSummary summarize_print(const Placement& placement, const PrintEstimate& estimate) {
  PrintSummary s;
  s.size_mm = placement.box_mm.size();
  s.scale_mm_per_unit = placement.scale;
  s.shrunk_to_fit = placement.shrunk_to_fit;
  s.rotation = placement.rotation;
  s.estimate = estimate;
  return s;
}

std::optional<FieldStatistics> field_statistics(std::span<const float> values) {
  if (values.empty()) return std::nullopt;
  std::vector<float> sorted(values.begin(), values.end());
  std::sort(sorted.begin(), sorted.end());
  const auto at = [&](double q) {
    return sorted[static_cast<std::size_t>(
        std::lround(q * static_cast<double>(sorted.size() - 1)))];
  };
  FieldStatistics s;
  s.mean = std::accumulate(sorted.begin(), sorted.end(), 0.0) / static_cast<double>(sorted.size());
  s.min = sorted.front();
  s.p05 = at(0.05);
  s.median = at(0.5);
  s.p95 = at(0.95);
  s.max = sorted.back();
  return s;
}

EnhanceReport make_report(const Result& result, InputSummary input, const CounterShade& shade,
                          const DetailScore& score, const StageSeconds& seconds) {
  EnhanceReport r;
  r.engine_version = kVersion;
  r.input = std::move(input);
  r.mesh = {result.prepare_report, result.mesh_mm.vertex_count(), result.mesh_mm.triangle_count()};
  r.params = result.params;
  r.estimate = summarize_print(result.placement, result.estimate);
  r.part = result.measures;
  const auto rays_cast = static_cast<double>(result.ao_rays_cast);
  r.ambient_occlusion = {
      field_statistics(result.ao), rays_cast,
      seconds.ambient_occlusion > 0 ? rays_cast / seconds.ambient_occlusion : 0.0};
  r.shading = {result.params.amplitude, shade.normaliser, shade.clamped_vertices,
               shade.clipped_fraction, field_statistics(result.difference)};
  r.detail_score = score;
  r.seconds = seconds;
  return r;
}

json print_figures_json(const PrintSummary& s) {
  json j = print_estimate_json(s.estimate);
  j["scale_mm_per_unit"] = s.scale_mm_per_unit;
  j["shrunk_to_fit"] = s.shrunk_to_fit;
  return j;
}

json prepare_report_json(const PrepareReport& r) {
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

json to_json(const EnhanceReport& r) {
  json j = {{"engine", {{"name", r.engine_name}, {"version", r.engine_version}}},
            {"input", input_json(r.input)},
            {"mesh", mesh_json(r.mesh)},
            {"params", params_to_json(r.params)},
            {"estimate", estimate_json(r.estimate, r.part)},
            {"ambient_occlusion", occlusion_json(r.ambient_occlusion)},
            {"shading", shading_json(r.shading)},
            {"detail_score", score_json(r.detail_score)},
            {"seconds", seconds_json(r.seconds)}};
  if (r.texture) j["texture"] = texture_json(*r.texture);
  if (r.output) j["output"] = *r.output;
  return j;
}

EnhanceReport report_from_json(const json& j) {
  const Members m(j, "");
  EnhanceReport r;
  const Members engine = m.object("engine");
  r.engine_name = engine.text("name");
  r.engine_version = engine.text("version");
  r.input = input_from(m.object("input"));
  r.mesh = mesh_from(m.object("mesh"));
  r.params = params_from(m);
  estimate_from(m.object("estimate"), r.estimate, r.part);
  r.ambient_occlusion = occlusion_from(m.object("ambient_occlusion"));
  r.shading = shading_from(m.object("shading"));
  r.detail_score = score_from(m.object("detail_score"));
  r.seconds = seconds_from(m.object("seconds"));
  if (m.has("texture")) r.texture = texture_from(m.object("texture"));
  if (m.has("output")) r.output = m.text("output");
  return r;
}

}  // namespace countershade
