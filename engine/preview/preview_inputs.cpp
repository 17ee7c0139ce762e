#include "engine/preview/preview_inputs.h"

#include <algorithm>
#include <array>
#include <string>

#include "engine/base/errors.h"
#include "engine/io/mesh_reader.h"
#include "engine/io/mesh_writer.h"
#include "engine/shading/convexity_glow.h"

namespace countershade {
namespace {

constexpr std::array<const char*, 5> kFieldNames = {"ao", "blurred", "base_r", "base_g", "base_b"};
constexpr const char* kGlowName = "glow";
constexpr const char* kThinName = "thin";

std::vector<float> take_field(std::vector<VertexFieldValues>& fields, const char* name,
                              std::size_t vertices, const std::filesystem::path& path) {
  const auto it = std::find_if(fields.begin(), fields.end(),
                               [&](const VertexFieldValues& f) { return f.name == name; });
  if (it == fields.end() || it->values.size() != vertices)
    throw MeshFormatError(
        {path.string(), {}, {}},
        std::string("not a preview inputs file: no vertex property '") + name + "'");
  return std::move(it->values);
}

std::vector<float> take_optional_field(std::vector<VertexFieldValues>& fields, const char* name,
                                       std::size_t vertices, const std::filesystem::path& path) {
  const auto it = std::find_if(fields.begin(), fields.end(),
                               [&](const VertexFieldValues& f) { return f.name == name; });
  if (it == fields.end()) return {};
  return take_field(fields, name, vertices, path);
}

}  // namespace

void write_preview_inputs(const std::filesystem::path& path, const Result& result) {
  const std::size_t n = result.mesh_mm.vertex_count();
  std::array<std::vector<float>, 3> base;
  for (auto& channel : base) channel.resize(n);
  for (std::size_t v = 0; v < n; ++v) {
    const Color3f c =
        result.params.base_color_from_scan ? result.mesh_mm.colors[v] : result.params.base_color;
    base[0][v] = c.r;
    base[1][v] = c.g;
    base[2][v] = c.b;
  }
  std::vector<NamedField> fields = {{kFieldNames[0], result.ao},
                                    {kFieldNames[1], result.blurred},
                                    {kFieldNames[2], base[0]},
                                    {kFieldNames[3], base[1]},
                                    {kFieldNames[4], base[2]}};
  if (!result.glow.empty()) fields.push_back({kGlowName, result.glow});
  if (!result.thin.empty()) fields.push_back({kThinName, result.thin});
  write_ply(path, result.mesh_mm, result.colors, fields);
}

PreviewInputs read_preview_inputs(const std::filesystem::path& path, const RunControl& control) {
  std::vector<VertexFieldValues> fields;
  ReadResult read = read_ply_with_fields(path, fields, control);
  const std::size_t n = read.mesh.vertex_count();
  if (!read.mesh.has_colors())
    throw MeshFormatError({path.string(), {}, {}}, "not a preview inputs file: no vertex colours");
  PreviewInputs inputs;
  inputs.ao = take_field(fields, kFieldNames[0], n, path);
  inputs.blurred = take_field(fields, kFieldNames[1], n, path);
  const auto r = take_field(fields, kFieldNames[2], n, path);
  const auto g = take_field(fields, kFieldNames[3], n, path);
  const auto b = take_field(fields, kFieldNames[4], n, path);
  inputs.base_colors.resize(n);
  for (std::size_t v = 0; v < n; ++v) inputs.base_colors[v] = {r[v], g[v], b[v]};
  inputs.glow = take_optional_field(fields, kGlowName, n, path);
  inputs.thin = take_optional_field(fields, kThinName, n, path);
  inputs.colors = std::move(read.mesh.colors);
  read.mesh.colors.clear();
  inputs.mesh_mm = std::move(read.mesh);
  return inputs;
}

std::vector<Color3f> preview_appearance(const PreviewInputs& inputs, PreviewKind kind) {
  return preview_appearance(kind, inputs.ao,
                            print_shading(inputs.blurred, inputs.glow, inputs.thin), inputs.colors,
                            Color3f{}, inputs.base_colors);
}

}  // namespace countershade
