#include "server/engine_adapter.h"

#include <array>
#include <cstddef>
#include <fstream>

#include "engine/atomic_file.h"
#include "engine/enhance.h"
#include "engine/params.h"

namespace countershade::server {
namespace {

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

  nlohmann::json run(const std::filesystem::path& input, const nlohmann::json& params,
                     const std::filesystem::path& out_dir, const RunControl& control) override {
    const Result result = enhance_file(input, params_from_json(params), control);
    write_result(out_dir / "result.ply", result);
    write_result(out_dir / "result.wrl", result);
    write_file_atomically(out_dir / "report.json", result.report.dump(2));
    return result.report;
  }
};

}  // namespace

std::unique_ptr<JobEngine> make_engine_adapter() {
  return std::make_unique<EngineAdapter>();
}

}  // namespace countershade::server
