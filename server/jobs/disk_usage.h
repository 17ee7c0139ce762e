#pragma once
// How much the data dir takes and how much its file system has left, for retention, the upload
// reserve and /metrics. Both only read; errors (a file removed while counted) count as nothing.

#include <cstdint>
#include <filesystem>

namespace countershade::server {

/// Bytes of the regular files under `folder` (0 when it does not exist).
std::uint64_t folder_bytes(const std::filesystem::path& folder);
/// Bytes an unprivileged process may still write on the file system holding `path`.
std::uint64_t free_bytes(const std::filesystem::path& path);

}  // namespace countershade::server
