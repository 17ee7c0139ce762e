#pragma once
// result.zip: a textured result as ZPrint takes it, the VRML and the PNG(s) its ImageTextures
// name, side by side at the archive's root. Made with the job's other results (a download
// never waits for it, and a run that fails leaves none), through libzip in memory and then
// engine/base/atomic_file.h, so it appears under its name only when complete and fsynced.

#include <filesystem>
#include <vector>

namespace countershade::server {

/// Each file goes in under its own name: PNGs stored as they are (already compressed), the
/// rest deflated. Throws IoError naming the file that cannot be read or the archive.
void write_result_zip(const std::filesystem::path& zip,
                      const std::vector<std::filesystem::path>& files);

}  // namespace countershade::server
