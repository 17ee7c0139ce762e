#pragma once
// PNG decoding into an Image (8-bit RGB) with libpng's simplified API, which converts every
// PNG colour type and depth (grey, palette, 16-bit, alpha) to 8-bit sRGB-encoded RGB; an alpha
// channel is composited over black. A photo is read as it was encoded: no gamma is undone here
// (engine/calibration/ linearises photos with the printed grey wedge instead).

#include <cstddef>
#include <filesystem>
#include <span>
#include <string>

#include "engine/base/image.h"

namespace countershade {

/// The image in a PNG file's bytes. Throws IoError naming `what` (e.g. the file name) when the
/// bytes are not a PNG image libpng can decode.
Image decode_png(std::span<const std::byte> bytes, const std::string& what = "PNG data");

/// Reads and decodes a PNG file. Throws IoError if it cannot be read or is not a PNG image.
Image read_png(const std::filesystem::path& path);

}  // namespace countershade
