#include "server/jobs/engine_adapter.h"

#include <array>
#include <cstddef>
#include <fstream>

#include "engine/base/atomic_file.h"
#include "engine/io/png_writer.h"
#include "engine/pipeline/enhance.h"
#include "engine/pipeline/params.h"
#include "engine/preview/preview.h"
#include "engine/preview/preview_inputs.h"

namespace countershade::server {
namespace {

// Beside the results in a job's folder: what later previews are rendered from, and them.
const std::filesystem::path kPreviewInputs = "preview-inputs.ply";
const std::filesystem::path kPreviewsDir = "previews";

void render_to(const PreviewRenderer& renderer, std::span<const Color3f> appearance,
               const PreviewRequest& request, const std::filesystem::path& png_path,
               const RunControl& control) {
  std::filesystem::create_directories(png_path.parent_path());
  write_png(png_path, renderer.render(appearance, preview_view_from_string(request.view),
                                      request.size_px, 2, control));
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
                            "' is not a mesh format this server reads (PLY, OBJ, OFF, STL, DRC)");
  }

  MeshHeader probe(const std::filesystem::path& file) override { return probe_mesh(file); }

  EnhanceReport run(const std::filesystem::path& input, const nlohmann::json& params,
                    const std::filesystem::path& out_dir, const RunControl& control) override {
    const Result result = enhance_file(input, params_from_json(params), control);
    write_result(out_dir / "result.ply", result);
    write_result(out_dir / "result.wrl", result);
    // The page shows these as soon as the job has succeeded, so they are made now, from the
    // result in memory, with one ray scene; before report.json, which marks the run complete.
    write_preview_inputs(out_dir / kPreviewInputs, result);
    const PreviewRenderer renderer(result.mesh_mm);
    for (const PreviewRequest& request : kDefaultPreviews) {
      render_to(renderer, preview_appearance(result, preview_kind_from_string(request.kind)),
                request, out_dir / kPreviewsDir / request.file_name(), control);
    }
    write_file_atomically(out_dir / "report.json", to_json(result.report).dump(2));
    return result.report;
  }

  void render_preview(const std::filesystem::path& job_dir, const PreviewRequest& request,
                      const std::filesystem::path& png_path, const RunControl& control) override {
    const auto inputs_path = job_dir / kPreviewInputs;
    if (!std::filesystem::exists(inputs_path))
      throw PreviewUnavailable("the job has no preview inputs (it ran before previews existed)");
    const PreviewInputs inputs = read_preview_inputs(inputs_path, control);
    const PreviewRenderer renderer(inputs.mesh_mm);
    render_to(renderer, preview_appearance(inputs, preview_kind_from_string(request.kind)), request,
              png_path, control);
  }
};

}  // namespace

std::unique_ptr<JobEngine> make_engine_adapter() {
  return std::make_unique<EngineAdapter>();
}

}  // namespace countershade::server
