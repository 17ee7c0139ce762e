#pragma once
// The downloads of a succeeded job, as its document lists them (`results`) and the routes
// under /api/v1/jobs/{id}/ serve them: what the run wrote into the job's folder (a job that
// ran before an output existed simply has fewer).

#include <filesystem>
#include <string>
#include <vector>

namespace countershade::server {

/// In the API's order: result.wrl, result.ply, result.3mf, result.obj, result.zip and
/// result.png (a textured result: the VRML with its image(s), and its one image), report.json.
std::vector<std::string> result_files(const std::filesystem::path& job_dir);

/// result.zip, for a textured result only: the bundle ZPrint takes (result.wrl and its PNGs).
inline constexpr const char* kResultZip = "result.zip";

}  // namespace countershade::server
