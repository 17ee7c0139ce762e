#include "engine/builds/pack_build.h"

#include <cmath>
#include <utility>

#include "engine/base/atomic_file.h"
#include "engine/base/errors.h"
#include "engine/geometry/print_estimate.h"
#include "engine/geometry/vertex_normals.h"
#include "engine/io/mesh_reader.h"
#include "engine/io/mesh_writer.h"
#include "engine/io/output_format.h"
#include "engine/io/png_writer.h"
#include "engine/packing/build_report.h"
#include "engine/preview/preview.h"

namespace countershade {
namespace {

// BUILD.wrl for one build; BUILD-1.wrl, BUILD-2.wrl, ... for several (the same for pictures).
std::filesystem::path build_path(const std::filesystem::path& output, std::size_t index,
                                 std::size_t count) {
  if (count == 1) return output;
  std::filesystem::path p = output;
  p.replace_filename(output.stem().string() + "-" + std::to_string(index + 1) +
                     output.extension().string());
  return p;
}

// A picture of what will come out of the powder: the build's parts in their colours, lit by a
// light at the camera (so shapes read from every side), from above or from the front.
void write_build_picture(const std::filesystem::path& path, std::span<const TriangleMesh> placed,
                         std::span<const std::span<const Color3f>> colors, const PreviewView& view,
                         const RunControl& control) {
  TriangleMesh build;
  std::vector<Color3f> shaded;
  for (std::size_t i = 0; i < placed.size(); ++i) {
    const auto base = static_cast<std::uint32_t>(build.positions.size());
    build.positions.insert(build.positions.end(), placed[i].positions.begin(),
                           placed[i].positions.end());
    for (const Triangle& t : placed[i].triangles)
      build.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
    shaded.insert(shaded.end(), colors[i].begin(), colors[i].end());
  }
  const std::vector<Vec3f> normals = vertex_normals(build, NormalWeighting::area);
  const Vec3f towards_camera = normalized(-view.direction);
  for (std::size_t v = 0; v < shaded.size(); ++v) {
    const float light = 0.35f + 0.65f * std::abs(dot(normals[v], towards_camera));
    shaded[v] = {shaded[v].r * light, shaded[v].g * light, shaded[v].b * light};
  }
  const PreviewRenderer renderer(build);
  write_png(path, renderer.render(shaded, view, 768, 2, control));
}

// One build's VRML or 3MF and pictures; returns the files written.
std::vector<std::filesystem::path> write_build(std::span<const PackPart> parts,
                                               const PackedBuild& build, std::size_t index,
                                               std::size_t count, const PackOutputs& outputs,
                                               const RunControl& control) {
  std::vector<TriangleMesh> placed;
  std::vector<std::span<const Color3f>> colors;
  for (const PartPlacement& p : build.placements) {
    placed.push_back(placed_part(parts[p.part].mesh_mm, p));
    colors.emplace_back(parts[p.part].mesh_mm.colors);
  }
  std::vector<MeshPart> shapes;
  for (std::size_t i = 0; i < placed.size(); ++i) shapes.push_back({placed[i], colors[i]});
  std::vector<std::filesystem::path> files{build_path(outputs.build, index, count)};
  // ZPrint's VRML, or a 3MF (an object and a build item per part) by the file's extension.
  if (output_format_of(files.front()) == OutputFormat::threemf) {
    write_3mf(files.front(), shapes);
  } else {
    write_vrml(files.front(), shapes);
  }
  for (const auto& [picture, view] : {std::pair{outputs.top_picture, PreviewView::top()},
                                      std::pair{outputs.front_picture, PreviewView::front()}}) {
    if (!picture) continue;
    files.push_back(build_path(*picture, index, count));
    write_build_picture(files.back(), placed, colors, view, control);
  }
  return files;
}

}  // namespace

std::vector<PackPart> read_pack_parts(std::span<const PackInput> inputs,
                                      const RunControl& control) {
  std::vector<PackPart> parts;
  for (const PackInput& input : inputs) {
    ReadResult read = read_mesh(input.file, control);
    if (!read.mesh.has_colors())
      read.mesh.colors.assign(read.mesh.vertex_count(), {0.5f, 0.5f, 0.5f});
    parts.push_back({input.name, std::move(read.mesh)});
  }
  return parts;
}

PackBuildResult pack_build(std::span<const PackPart> parts, const PackOptions& options,
                           double layer_mm, const PackOutputs& outputs, const RunControl& control) {
  // Refused before the packing's minutes are spent: a layer the printer cannot print.
  (void)estimate_print(1.0, layer_mm, options.printer);
  PackBuildResult out;
  out.packing = pack_builds(parts, options, control);
  if (control.on_progress) control.on_progress(Stage::write, 0.0);
  control.checkpoint();

  PackResult written = out.packing;
  if (outputs.max_builds > 0 && written.builds.size() > outputs.max_builds)
    written.builds.resize(outputs.max_builds);
  BuildFiles files;
  for (const PackPart& part : parts) files.part_files.push_back(part.name);
  try {
    for (std::size_t b = 0; b < written.builds.size(); ++b) {
      const auto build_files =
          write_build(parts, written.builds[b], b, written.builds.size(), outputs, control);
      files.build_files.push_back(build_files.front().string());
      out.files.insert(out.files.end(), build_files.begin(), build_files.end());
    }
  } catch (const IoError& e) {
    throw IoError(std::string("cannot write the build: ") + e.what());
  }
  // One report, for the file and for the caller.
  out.report = build_report_json(written, options, files, layer_mm);
  out.report["builds_needed"] = out.packing.builds.size();
  try {
    if (outputs.report) {
      write_file_atomically(*outputs.report, out.report.dump(2) + "\n");
      out.files.push_back(*outputs.report);
    }
  } catch (const IoError& e) {
    throw IoError(std::string("cannot write the build report: ") + e.what());
  }
  if (control.on_progress) control.on_progress(Stage::write, 1.0);
  return out;
}

}  // namespace countershade
