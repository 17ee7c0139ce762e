#include "server/jobs/result_files.h"

#include <array>
#include <system_error>

namespace countershade::server {

std::vector<std::string> result_files(const std::filesystem::path& job_dir) {
  static constexpr std::array<const char*, 7> kNames = {"result.wrl", "result.ply", "result.3mf",
                                                        "result.obj", kResultZip,   "result.png",
                                                        "report.json"};
  std::vector<std::string> present;
  for (const char* name : kNames) {
    std::error_code ec;
    if (std::filesystem::is_regular_file(job_dir / name, ec)) present.emplace_back(name);
  }
  return present;
}

}  // namespace countershade::server
