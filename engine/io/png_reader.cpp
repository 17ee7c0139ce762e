#include "engine/io/png_reader.h"

#include <png.h>

#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "engine/base/errors.h"

namespace countershade {
namespace {

static_assert(sizeof(Rgb8) == 3, "Image rows are filled by libpng as packed RGB bytes");

// A photo larger than this is refused before any pixel memory is taken: 100 megapixels is far
// beyond what a calibration needs and keeps a hostile header from asking for gigabytes.
constexpr png_uint_32 kMaxPixels = 100'000'000;

}  // namespace

Image decode_png(std::span<const std::byte> bytes, const std::string& what) {
  // The simplified API reports its errors through the control structure and never longjmps
  // through our frames; png_image_free releases everything it allocated on every path.
  png_image png;
  std::memset(&png, 0, sizeof png);
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&png, bytes.data(), bytes.size())) {
    const std::string message = png.message;
    png_image_free(&png);
    throw IoError(what + ": not a PNG image libpng can read (" + message + ")");
  }
  if (png.width == 0 || png.height == 0 ||
      static_cast<std::uint64_t>(png.width) * png.height > kMaxPixels ||
      png.width > static_cast<png_uint_32>(std::numeric_limits<int>::max())) {
    const std::string size = std::to_string(png.width) + " x " + std::to_string(png.height);
    png_image_free(&png);
    throw IoError(what + ": a PNG of " + size + " pixels is empty or too large to read");
  }
  png.format = PNG_FORMAT_RGB;
  Image image(static_cast<int>(png.width), static_cast<int>(png.height));
  const png_color black{0, 0, 0};
  if (!png_image_finish_read(&png, &black, image.pixels().data(), 0, nullptr)) {
    const std::string message = png.message;
    png_image_free(&png);
    throw IoError(what + ": the PNG image is damaged (" + message + ")");
  }
  png_image_free(&png);
  return image;
}

Image read_png(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path.string() + ": cannot open the file");
  std::vector<char> chars((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw IoError(path.string() + ": cannot read the file");
  const auto* data = reinterpret_cast<const std::byte*>(chars.data());
  return decode_png(std::span(data, chars.size()), path.string());
}

}  // namespace countershade
