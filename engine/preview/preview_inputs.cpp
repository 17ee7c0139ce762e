#include "engine/preview/preview_inputs.h"

#include <algorithm>
#include <array>
#include <fstream>
#include <optional>
#include <string>
#include <string_view>

#include "engine/base/errors.h"
#include "engine/io/mesh_reader.h"
#include "engine/io/mesh_writer.h"
#include "engine/shading/convexity_glow.h"

namespace countershade {
namespace {

constexpr std::array<const char*, 5> kFieldNames = {"ao", "blurred", "base_r", "base_g", "base_b"};
constexpr const char* kGlowName = "glow";
constexpr const char* kThinName = "thin";
constexpr std::string_view kTextureKey = "preview_texture";

/// The texture file a preview inputs PLY names in its header, if any: the argument of its
/// `comment preview_texture` line, a file name beside it (nothing else is accepted).
std::optional<std::filesystem::path> named_texture_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path.string() + ": cannot open the file");
  std::string head(std::size_t{64} << 10, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  head.resize(std::min(head.size(), head.find("end_header")));
  const std::string line = "\ncomment " + std::string(kTextureKey) + " ";
  const std::size_t at = head.find(line);
  if (at == std::string::npos) return std::nullopt;
  const std::size_t begin = at + line.size();
  const std::string name = head.substr(begin, head.find_first_of("\r\n", begin) - begin);
  if (name.empty() || name == "." || name == ".." || name.find('/') != std::string::npos)
    throw MeshFormatError({path.string(), {}, {}},
                          "the preview texture file '" + name + "' is not a file name");
  return path.parent_path() / name;
}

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
  std::vector<std::string> comments;
  if (result.textured_mm) {
    // First, so that a PLY naming it never names a file not yet complete.
    std::filesystem::path texture = path;
    texture.replace_extension(".texture");
    write_preview_texture(texture, *result.textured_mm, result.scan_images);
    comments.push_back(std::string(kTextureKey) + " " + texture.filename().string());
  }
  write_ply(path, result.mesh_mm, result.colors, fields, comments);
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
  if (const auto texture = named_texture_file(path)) {
    if (!std::filesystem::exists(*texture))
      throw MeshFormatError(
          {path.string(), {}, {}},
          "the preview texture file " + texture->filename().string() + " it names is missing");
    inputs.texture = read_preview_texture(*texture, inputs.mesh_mm.vertex_count(),
                                          inputs.mesh_mm.triangle_count());
  }
  return inputs;
}

std::vector<Color3f> preview_appearance(const PreviewInputs& inputs, PreviewKind kind) {
  return preview_appearance(kind, inputs.ao,
                            print_shading(inputs.blurred, inputs.glow, inputs.thin), inputs.colors,
                            Color3f{}, inputs.base_colors);
}

TexturedAppearance textured_appearance(const PreviewInputs& inputs, PreviewKind kind) {
  if (!inputs.texture) throw Error("textured_appearance: the preview inputs have no texture");
  return textured_appearance(kind, inputs.texture->shaded, inputs.texture->scan_images, inputs.ao,
                             print_shading(inputs.blurred, inputs.glow, inputs.thin),
                             preview_appearance(inputs, kind));
}

Image render_preview(const PreviewRenderer& renderer, const PreviewInputs& inputs,
                     const PreviewOptions& options, const RunControl& control) {
  if (inputs.texture)
    return renderer.render(textured_appearance(inputs, options.kind), options.view, options.size_px,
                           options.supersampling, control);
  return renderer.render(preview_appearance(inputs, options.kind), options.view, options.size_px,
                         options.supersampling, control);
}

}  // namespace countershade
