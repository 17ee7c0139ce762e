#include "server/jobs/disk_usage.h"

#include <system_error>

namespace countershade::server {

std::uint64_t folder_bytes(const std::filesystem::path& folder) {
  std::error_code ec;
  std::uint64_t total = 0;
  for (auto it = std::filesystem::recursive_directory_iterator(folder, ec);
       !ec && it != std::filesystem::recursive_directory_iterator(); it.increment(ec)) {
    std::error_code size_ec;
    if (!it->is_regular_file(size_ec)) continue;
    const auto size = it->file_size(size_ec);
    if (!size_ec) total += size;
  }
  return total;
}

std::uint64_t free_bytes(const std::filesystem::path& path) {
  std::error_code ec;
  const auto space = std::filesystem::space(path, ec);
  return ec ? 0 : space.available;
}

}  // namespace countershade::server
