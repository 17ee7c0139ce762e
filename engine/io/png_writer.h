#pragma once
// PNG encoding of an Image (8-bit RGB, no interlacing) with libpng. libpng's errors never
// unwind through C++ frames: they are caught at the C boundary and rethrown as IoError.

#include <cstddef>
#include <filesystem>
#include <vector>

#include "engine/base/image.h"

namespace countershade {

/// The PNG file's bytes. Throws IoError if libpng fails or the image is empty.
std::vector<std::byte> encode_png(const Image& image);

/// Writes the PNG through AtomicFile: the file appears complete or not at all.
void write_png(const std::filesystem::path& path, const Image& image);

}  // namespace countershade
