// JPEG through libjpeg's classic API. libjpeg reports fatal errors through error_exit, which
// must not return; it longjmps back into decode_jpeg_rows, whose frame holds only trivially
// destructible objects, so no C++ destructor is skipped. The pixels go into an Image sized
// from the header by the caller.
#include "engine/io/image_reader.h"

#include <csetjmp>
#include <cstdio>
// jpeglib.h needs FILE and size_t declared first.
#include <jpeglib.h>

#include <array>
#include <fstream>
#include <iterator>
#include <vector>

#include "engine/base/errors.h"
#include "engine/io/png_reader.h"

namespace countershade {
namespace {

constexpr std::uint64_t kMaxPixels = 100'000'000;  // as png_reader.cpp

struct JpegError {
  jpeg_error_mgr manager;
  std::jmp_buf jump;
  std::array<char, JMSG_LENGTH_MAX> message;
};

extern "C" void jpeg_fail(j_common_ptr info) {
  auto* error = reinterpret_cast<JpegError*>(info->err);
  (*info->err->format_message)(info, error->message.data());
  std::longjmp(error->jump, 1);
}

extern "C" void jpeg_quiet(j_common_ptr /*info*/, int /*level*/) {}

/// Header then rows; returns false with error.message set on any libjpeg failure. width and
/// height are set after the header; `allocate` is called once with them and returns the
/// buffer of width x height x 3 bytes.
template <typename Allocate>
bool decode_jpeg_rows(std::span<const std::byte> bytes, JpegError& error, Allocate& allocate) {
  jpeg_decompress_struct info{};
  info.err = jpeg_std_error(&error.manager);
  error.manager.error_exit = jpeg_fail;
  error.manager.emit_message = jpeg_quiet;
  if (setjmp(error.jump)) {
    jpeg_destroy_decompress(&info);
    return false;
  }
  jpeg_create_decompress(&info);
  jpeg_mem_src(&info, reinterpret_cast<const unsigned char*>(bytes.data()),
               static_cast<unsigned long>(bytes.size()));
  jpeg_read_header(&info, TRUE);
  info.out_color_space = JCS_RGB;
  unsigned char* pixels = allocate(info.image_width, info.image_height, info.jpeg_color_space);
  if (pixels == nullptr) {
    jpeg_destroy_decompress(&info);
    return true;  // refused by the caller, which knows why
  }
  jpeg_start_decompress(&info);
  while (info.output_scanline < info.output_height) {
    JSAMPROW row = pixels + std::size_t{info.output_scanline} * info.output_width * 3;
    jpeg_read_scanlines(&info, &row, 1);
  }
  jpeg_finish_decompress(&info);
  jpeg_destroy_decompress(&info);
  return true;
}

std::vector<char> file_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path.string() + ": cannot open the file");
  std::vector<char> chars((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw IoError(path.string() + ": cannot read the file");
  return chars;
}

}  // namespace

Image decode_jpeg(std::span<const std::byte> bytes, const std::string& what) {
  static_assert(sizeof(Rgb8) == 3, "libjpeg fills Image rows as packed RGB bytes");
  Image image;
  std::string refusal;
  auto allocate = [&](JDIMENSION width, JDIMENSION height, J_COLOR_SPACE space) -> unsigned char* {
    if (space == JCS_CMYK || space == JCS_YCCK) {
      refusal = "a CMYK JPEG cannot be read as a colour texture";
    } else if (width == 0 || height == 0 || std::uint64_t{width} * height > kMaxPixels) {
      refusal = "a JPEG of " + std::to_string(width) + " x " + std::to_string(height) +
                " pixels is empty or too large to read";
    } else {
      image = Image(static_cast<int>(width), static_cast<int>(height));
      return reinterpret_cast<unsigned char*>(image.pixels().data());
    }
    return nullptr;
  };
  JpegError error{};
  if (!decode_jpeg_rows(bytes, error, allocate))
    throw IoError(what + ": not a JPEG image libjpeg can read (" + error.message.data() + ")");
  if (!refusal.empty()) throw IoError(what + ": " + refusal);
  return image;
}

Image decode_image(std::span<const std::byte> bytes, const std::string& what) {
  static constexpr unsigned char kPng[] = {0x89, 'P', 'N', 'G'};
  static constexpr unsigned char kJpeg[] = {0xff, 0xd8, 0xff};
  auto starts_with = [&](std::span<const unsigned char> magic) {
    if (bytes.size() < magic.size()) return false;
    for (std::size_t i = 0; i < magic.size(); ++i)
      if (static_cast<unsigned char>(bytes[i]) != magic[i]) return false;
    return true;
  };
  if (starts_with(kPng)) return decode_png(bytes, what);
  if (starts_with(kJpeg)) return decode_jpeg(bytes, what);
  throw IoError(what + ": not a PNG or JPEG image");
}

Image read_image(const std::filesystem::path& path) {
  const std::vector<char> chars = file_bytes(path);
  const auto* data = reinterpret_cast<const std::byte*>(chars.data());
  return decode_image(std::span(data, chars.size()), path.string());
}

}  // namespace countershade
