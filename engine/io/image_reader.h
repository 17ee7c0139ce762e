#pragma once
// Decoding texture images: PNG (libpng, engine/io/png_reader.h) and JPEG (libjpeg-turbo),
// recognised by their first bytes, into 8-bit RGB as encoded (sRGB for photos). Grey JPEGs
// become grey RGB; CMYK JPEGs are refused.

#include <cstddef>
#include <filesystem>
#include <span>
#include <string>

#include "engine/base/image.h"

namespace countershade {

/// The image in a JPEG file's bytes. Throws IoError naming `what` when libjpeg cannot decode
/// it, or when it is larger than 100 megapixels (checked from the header, before decoding).
Image decode_jpeg(std::span<const std::byte> bytes, const std::string& what = "JPEG data");

/// A PNG or a JPEG by its signature. Throws IoError naming `what` for anything else.
Image decode_image(std::span<const std::byte> bytes, const std::string& what);

/// Reads and decodes a PNG or JPEG file; IoError names the path when it cannot be opened.
Image read_image(const std::filesystem::path& path);

}  // namespace countershade
