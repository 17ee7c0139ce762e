#include "server/jobs/engine_adapter.h"

#include <array>
#include <cstddef>
#include <fstream>

#include "engine/base/atomic_file.h"
#include "engine/base/errors.h"
#include "engine/builds/pack_build.h"
#include "engine/io/output_format.h"
#include "engine/io/png_writer.h"
#include "engine/pipeline/enhance.h"
#include "engine/pipeline/params.h"
#include "engine/pipeline/texture_stage.h"
#include "engine/preview/preview.h"
#include "engine/preview/preview_inputs.h"
#include "server/jobs/result_files.h"
#include "server/jobs/result_zip.h"

namespace countershade::server {
namespace {

// Beside the results in a job's folder: what later previews are rendered from, and them.
const std::filesystem::path kPreviewInputs = "preview-inputs.ply";
const std::filesystem::path kPreviewsDir = "previews";

PreviewOptions options_of(const PreviewRequest& request) {
  PreviewOptions options;
  options.kind = preview_kind_from_string(request.kind);
  options.view = preview_view_from_string(request.view);
  options.size_px = request.size_px;
  return options;
}

void write_preview(const std::filesystem::path& png_path, const Image& image) {
  std::filesystem::create_directories(png_path.parent_path());
  write_png(png_path, image);
}

/// The job's stored preview inputs; PreviewUnavailable when there are none or they cannot be
/// read (a file cut short, a texture file missing), since the job itself is still fine.
PreviewInputs stored_inputs(const std::filesystem::path& path, const RunControl& control) {
  if (!std::filesystem::exists(path))
    throw PreviewUnavailable("the job has no preview inputs (it ran before previews existed)");
  try {
    return read_preview_inputs(path, control);
  } catch (const MeshFormatError& e) {
    throw PreviewUnavailable(std::string("the job's preview inputs cannot be read: ") + e.what());
  } catch (const IoError& e) {
    throw PreviewUnavailable(std::string("the job's preview inputs cannot be read: ") + e.what());
  }
}

class EngineAdapter final : public JobEngine {
 public:
  nlohmann::json apply_params(const nlohmann::json& request) override {
    return params_to_json(params_from_json(request));
  }

  MeshFormat recognise(const std::filesystem::path& file, const std::string& filename) override {
    std::array<std::byte, 4096> head{};
    std::ifstream in(file, std::ios::binary);
    in.read(reinterpret_cast<char*>(head.data()), head.size());
    const auto got = static_cast<std::size_t>(in.gcount());
    if (const auto format = sniff_format(std::span(head.data(), got))) return *format;
    if (const auto format = format_from_extension(filename)) return *format;
    throw UnsupportedFormat("'" + filename +
                            "' is not a mesh format this server reads (PLY, OBJ, OFF, STL, DRC, "
                            "WRL, glTF .gltf and .glb; or a ZIP of a textured scan)");
  }

  MeshHeader probe(const std::filesystem::path& file) override { return probe_mesh(file); }

  EnhanceReport run(const std::filesystem::path& input, const nlohmann::json& params,
                    const std::filesystem::path& out_dir, const RunControl& control) override {
    const Result result = enhance_file(input, params_from_json(params), control);
    // Every format a printer may take, so that a download never waits for a conversion.
    write_result(out_dir / "result.ply", result, OutputFormat::ply);
    write_result(out_dir / "result.wrl", result, OutputFormat::vrml);
    write_result(out_dir / "result.3mf", result, OutputFormat::threemf);
    write_result(out_dir / "result.obj", result, OutputFormat::obj);
    // A textured result's VRML names its PNGs: result.zip carries them together (for ZPrint).
    if (result.textured_mm) {
      std::vector<std::filesystem::path> files{out_dir / "result.wrl"};
      for (const auto& png :
           texture_files(out_dir / "result.wrl", result.textured_mm->images.size()))
        files.push_back(png);
      write_result_zip(out_dir / kResultZip, files);
    }
    // The page shows these as soon as the job has succeeded, so they are made now, from the
    // result in memory, with one ray scene; before report.json, which marks the run complete.
    write_preview_inputs(out_dir / kPreviewInputs, result);
    // A textured result's previews show its texture (engine/preview/preview.h).
    const PreviewRenderer renderer(result.mesh_mm);
    for (const PreviewRequest& request : kDefaultPreviews) {
      write_preview(out_dir / kPreviewsDir / request.file_name(),
                    countershade::render_preview(renderer, result, options_of(request), control));
    }
    write_file_atomically(out_dir / "report.json", to_json(result.report).dump(2));
    return result.report;
  }

  void render_preview(const std::filesystem::path& job_dir, const PreviewRequest& request,
                      const std::filesystem::path& png_path, const RunControl& control) override {
    const PreviewInputs inputs = stored_inputs(job_dir / kPreviewInputs, control);
    const PreviewRenderer renderer(inputs.mesh_mm);
    write_preview(png_path,
                  countershade::render_preview(renderer, inputs, options_of(request), control));
  }
};

// A build's report.json: the first build of the packing, flat, its parts named by job id.
nlohmann::json build_document_report(const nlohmann::json& packing) {
  nlohmann::json report = packing["builds"].at(0);
  report.erase("file");
  for (nlohmann::json& part : report["parts"]) {
    part["job_id"] = part["file"];
    part.erase("file");
  }
  for (const char* key : {"printer", "build_volume_mm", "gap_mm", "voxel_mm", "margin_mm", "rotate",
                          "rotate_step_deg"})
    report[key] = packing[key];
  return report;
}

}  // namespace

void check_build_part(const std::string& job_id, double size_x_mm, double size_y_mm,
                      double size_z_mm, double gap_mm, PackOptions::Rotation rotation,
                      const PrinterProfile& printer) {
  PackOptions options;
  options.printer = printer;
  options.gap_mm = gap_mm;
  options.rotation = rotation;
  try {
    require_box_fits(0, job_id, {size_x_mm, size_y_mm, size_z_mm}, options);
  } catch (const PartDoesNotFitError& e) {
    throw PartTooLarge(job_id, std::string(e.what()).replace(0, 6, "job"));
  }
}

BuildPlan plan_build_with_engine(const BuildPlanRequest& request, const RunControl& control) {
  std::vector<PackInput> inputs;
  for (const auto& part : request.parts) inputs.push_back({part.job_id, part.file});
  const std::vector<PackPart> parts = read_pack_parts(inputs, control);
  PackOptions options;
  options.printer = request.printer;
  options.gap_mm = request.gap_mm;
  options.rotation = request.rotation;
  PackOutputs outputs;
  outputs.build = request.out_dir / "result.wrl";
  outputs.top_picture = request.out_dir / "top.png";
  outputs.front_picture = request.out_dir / "front.png";
  outputs.max_builds = 1;  // one build is one print: the rest is left over
  PackBuildResult packed;
  try {
    packed = pack_build(parts, options, request.printer.layer_choices_mm.front(), outputs, control);
  } catch (const PartDoesNotFitError& e) {
    throw PartTooLarge(parts.at(e.part()).name, e.what());
  }
  BuildPlan plan;
  plan.report = build_document_report(packed.report);
  plan.builds_needed = static_cast<int>(packed.packing.builds.size());
  std::vector<bool> in_build(parts.size(), false);
  for (const PartPlacement& p : packed.packing.builds.front().placements) in_build[p.part] = true;
  for (std::size_t i = 0; i < parts.size(); ++i)
    if (!in_build[i]) plan.left_over_jobs.push_back(parts[i].name);
  // Last: a build folder with report.json holds a complete build.
  write_file_atomically(request.out_dir / "report.json", plan.report.dump(2));
  return plan;
}

std::unique_ptr<JobEngine> make_engine_adapter() {
  return std::make_unique<EngineAdapter>();
}

}  // namespace countershade::server
