#include "support/job_results.h"

#include <filesystem>
#include <fstream>

#include "engine/io/mesh_reader.h"
#include "support/http_client.h"

namespace countershade::testing {

std::string result_problem(std::uint16_t port, const std::string& id,
                           const nlohmann::json& committed_report, const std::string& scratch) {
  const std::string base = "/api/v1/jobs/" + id + "/";
  const auto report = http_get(port, base + "report.json");
  if (report.status != 200u) return "report.json: HTTP " + std::to_string(report.status);
  const auto served = nlohmann::json::parse(report.body, nullptr, false);
  if (served.is_discarded()) return "report.json is not JSON (half a file?)";
  if (served != committed_report) return "report.json is not the committing attempt's report";

  const auto vertices = served["mesh"]["vertices"].get<std::size_t>();
  const auto triangles = served["mesh"]["triangles"].get<std::size_t>();
  const auto ply = http_get(port, base + "result.ply");
  if (ply.status != 200u) return "result.ply: HTTP " + std::to_string(ply.status);
  const auto file = std::filesystem::path(scratch) / (id + ".ply");
  std::ofstream(file, std::ios::binary) << ply.body;
  try {
    const auto mesh = read_mesh(file).mesh;
    std::filesystem::remove(file);
    if (mesh.vertex_count() != vertices || mesh.triangle_count() != triangles) {
      return "result.ply has " + std::to_string(mesh.vertex_count()) + " vertices and " +
             std::to_string(mesh.triangle_count()) + " triangles, the report " +
             std::to_string(vertices) + " and " + std::to_string(triangles);
    }
  } catch (const std::exception& e) {
    return std::string("result.ply does not read: ") + e.what();
  }

  const auto wrl = http_get(port, base + "result.wrl");
  if (wrl.status != 200u) return "result.wrl: HTTP " + std::to_string(wrl.status);
  if (!wrl.body.starts_with("#VRML V2.0 utf8") ||
      wrl.body.find_last_not_of(" \n") == std::string::npos ||
      wrl.body[wrl.body.find_last_not_of(" \n")] != '}') {
    return "result.wrl is not a whole VRML file";
  }
  return "";
}

}  // namespace countershade::testing
