// `countershade pack`: finished parts (the PLY files enhance wrote, in mm with their colours)
// packed into as few Z450 builds as possible, each written as one VRML file that ZPrint reads
// as one job, with a build report.
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/arguments.h"
#include "cli/cli_run.h"
#include "cli/commands.h"
#include "cli/exit_code.h"
#include "engine/base/atomic_file.h"
#include "engine/base/errors.h"
#include "engine/geometry/print_estimate.h"
#include "engine/geometry/vertex_normals.h"
#include "engine/io/mesh_reader.h"
#include "engine/io/mesh_writer.h"
#include "engine/io/png_writer.h"
#include "engine/packing/build_packer.h"
#include "engine/packing/build_report.h"
#include "engine/preview/preview.h"

namespace countershade::cli {
namespace {

struct PackCommand {
  std::vector<std::string> inputs;
  std::filesystem::path output;
  std::optional<std::string> report;
  std::optional<std::filesystem::path> top_picture, side_picture;  // PNG, per build
  PackOptions options;
  double layer_mm = z450().layer_choices_mm.front();
  bool quiet = false;
  std::optional<std::string> threads;
};

PackCommand pack_command(Args args) {
  Arguments a(args);
  PackCommand c;
  std::optional<std::string> out = a.value("-o");
  if (!out) out = a.value("--output");
  c.report = a.value("--report");
  for (const auto& [flag, picture] :
       {std::pair{"--preview", &c.top_picture}, std::pair{"--preview-side", &c.side_picture}}) {
    if (const auto value = a.value(flag)) {
      if (std::filesystem::path(*value).extension() != ".png")
        throw UsageError(std::string(flag) + " " + *value + ": the picture must end in .png");
      *picture = *value;
    }
  }
  if (const auto gap = a.value("--gap-mm"))
    c.options.gap_mm = Arguments::to_number(*gap, "--gap-mm");
  if (const auto voxel = a.value("--voxel-mm"))
    c.options.voxel_mm = Arguments::to_number(*voxel, "--voxel-mm");
  if (const auto layer = a.value("--layer-mm"))
    c.layer_mm = Arguments::to_number(*layer, "--layer-mm");
  if (const auto rotate = a.value("--rotate")) {
    if (*rotate == "none") {
      c.options.rotation = PackOptions::Rotation::none;
    } else if (*rotate != "quarter") {
      throw UsageError("--rotate " + *rotate + ": must be none or quarter");
    }
  }
  c.threads = a.value("--threads");
  c.quiet = a.flag("--quiet");
  c.inputs = a.positionals();
  if (c.inputs.empty()) throw UsageError("pack needs at least one PART file");
  if (!out) throw UsageError("pack needs -o BUILD.wrl");
  c.output = *out;
  if (c.output.extension() != ".wrl")
    throw UsageError("-o " + *out + ": the build must end in .wrl");
  // Refused before anything is read: a layer the printer cannot print.
  (void)estimate_print(1.0, c.layer_mm);
  return c;
}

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

}  // namespace

int run_pack(Args args) {
  const PackCommand c = pack_command(args);
  CliRun run(c.quiet, c.threads);
  std::vector<PackPart> parts;
  for (const std::string& input : c.inputs) {
    ReadResult read = read_mesh(input, run.control());
    if (!read.mesh.has_colors())
      read.mesh.colors.assign(read.mesh.vertex_count(), {0.5f, 0.5f, 0.5f});
    parts.push_back({input, std::move(read.mesh)});
  }
  const PackResult result = pack_builds(parts, c.options, run.control());
  run.display().update(Stage::write, 0.0);
  run.control().checkpoint();

  BuildFiles files;
  for (const std::string& input : c.inputs) files.part_files.push_back(input);
  try {
    for (std::size_t b = 0; b < result.builds.size(); ++b) {
      const std::filesystem::path path = build_path(c.output, b, result.builds.size());
      std::vector<TriangleMesh> placed;
      for (const PartPlacement& p : result.builds[b].placements)
        placed.push_back(placed_part(parts[p.part].mesh_mm, p));
      std::vector<VrmlShape> shapes;
      for (std::size_t i = 0; i < placed.size(); ++i)
        shapes.push_back({placed[i], parts[result.builds[b].placements[i].part].mesh_mm.colors});
      write_vrml(path, shapes);
      files.build_files.push_back(path.string());
      std::vector<std::span<const Color3f>> colors;
      for (const PartPlacement& p : result.builds[b].placements)
        colors.emplace_back(parts[p.part].mesh_mm.colors);
      for (const auto& [picture, view] : {std::pair{c.top_picture, PreviewView::top()},
                                          std::pair{c.side_picture, PreviewView::front()}}) {
        if (picture)
          write_build_picture(build_path(*picture, b, result.builds.size()), placed, colors, view,
                              run.control());
      }
    }
  } catch (const IoError& e) {
    throw std::runtime_error(std::string("cannot write the build: ") + e.what());
  }
  // One report, for the file and for what is printed.
  const nlohmann::json report = build_report_json(result, c.options, files, c.layer_mm);
  try {
    if (c.report) write_file_atomically(*c.report, report.dump(2) + "\n");
  } catch (const IoError& e) {
    throw std::runtime_error(std::string("cannot write the build report: ") + e.what());
  }
  run.display().update(Stage::write, 1.0);
  run.display().close();

  if (!c.quiet) {
    if (result.builds.size() > 1)
      std::printf("the %zu parts need %zu builds\n", parts.size(), result.builds.size());
    for (const nlohmann::json& b : report["builds"]) {
      std::printf(
          "wrote %s: %zu parts, %.1f mm high, %ld layers, about %.0f min to print (+%.0f min "
          "drying), packing density %.1f %%\n",
          b["file"].get<std::string>().c_str(), b["parts"].size(), b["height_mm"].get<double>(),
          b["layers"].get<long>(), b["print_minutes"]["nominal"].get<double>(),
          b["drying_minutes"].get<double>(), 100 * b["packing_density"].get<double>());
    }
    if (c.report) std::printf("report: %s\n", c.report->c_str());
  }
  return to_int(ExitCode::ok);
}

}  // namespace countershade::cli
