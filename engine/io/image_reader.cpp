// JPEG through libjpeg's classic API. libjpeg reports fatal errors through error_exit, which
// must not return; it longjmps back into decode_jpeg_rows, whose frame holds only trivially
// destructible objects, so no C++ destructor is skipped. The pixels go into an Image sized
// from the header by allocate_rgb, which is never inlined into that frame: inlined, its
// std::string's locals would live across the longjmp (GCC's -Wclobbered said so at -O1).
#include "engine/io/image_reader.h"

#include <csetjmp>
#include <cstdio>
// jpeglib.h needs FILE and size_t declared first.
#include <jpeglib.h>

#include <array>
#include <fstream>
#include <iterator>
#include <string>
#include <utility>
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

/// Where a JPEG's pixels go: the image, or why it was refused.
struct JpegTarget {
  Image image;
  std::string refusal;
};

/// Sizes target.image from the header and returns its bytes, or sets target.refusal and
/// returns nullptr (CMYK, empty or too large).
[[gnu::noinline]] unsigned char* allocate_rgb(JpegTarget& target, JDIMENSION width,
                                              JDIMENSION height, J_COLOR_SPACE space) {
  if (space == JCS_CMYK || space == JCS_YCCK) {
    target.refusal = "a CMYK JPEG cannot be read as a colour texture";
  } else if (width == 0 || height == 0 || std::uint64_t{width} * height > kMaxPixels) {
    target.refusal = "a JPEG of " + std::to_string(width) + " x " + std::to_string(height) +
                     " pixels is empty or too large to read";
  } else {
    target.image = Image(static_cast<int>(width), static_cast<int>(height));
    return reinterpret_cast<unsigned char*>(target.image.pixels().data());
  }
  return nullptr;
}

/// Header then rows; returns false with error.message set on any libjpeg failure, true when
/// decoded or refused by allocate_rgb (target.refusal says why).
bool decode_jpeg_rows(std::span<const std::byte> bytes, JpegError& error, JpegTarget& target) {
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
  unsigned char* pixels =
      allocate_rgb(target, info.image_width, info.image_height, info.jpeg_color_space);
  if (pixels == nullptr) {
    jpeg_destroy_decompress(&info);
    return true;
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
  JpegTarget target;
  JpegError error{};
  if (!decode_jpeg_rows(bytes, error, target))
    throw IoError(what + ": not a JPEG image libjpeg can read (" + error.message.data() + ")");
  if (!target.refusal.empty()) throw IoError(what + ": " + target.refusal);
  return std::move(target.image);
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
