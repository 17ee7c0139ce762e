#include "engine/io/png_writer.h"

#include <png.h>

#include <csetjmp>
#include <cstring>
#include <new>
#include <string>

#include "engine/base/atomic_file.h"
#include "engine/base/errors.h"

namespace countershade {
namespace {

static_assert(sizeof(Rgb8) == 3, "Image rows are handed to libpng as packed RGB bytes");

// What the C callbacks share with encode_rows(). Only trivially destructible members, so that
// a longjmp out of libpng skips no destructor.
struct EncodeState {
  std::vector<std::byte>* output = nullptr;
  char message[200] = {};
};

void record(EncodeState& state, const char* message) {
  std::strncpy(state.message, message ? message : "unknown error", sizeof state.message - 1);
}

// libpng requires the error handler not to return. It runs inside libpng's C frames, so it
// leaves through libpng's own longjmp to the setjmp in encode_rows(), never by throwing.
[[noreturn]] void on_error(png_structp png, png_const_charp message) {
  record(*static_cast<EncodeState*>(png_get_error_ptr(png)), message);
  png_longjmp(png, 1);
}

void on_warning(png_structp, png_const_charp) {}  // nothing we write can warn usefully

void on_write(png_structp png, png_bytep data, png_size_t length) {
  auto* state = static_cast<EncodeState*>(png_get_io_ptr(png));
  bool failed = false;
  try {
    const auto* bytes = reinterpret_cast<const std::byte*>(data);
    state->output->insert(state->output->end(), bytes, bytes + length);
  } catch (...) {
    failed = true;  // out of memory: leave the catch block before jumping out
  }
  if (failed) png_error(png, "out of memory while encoding");
}

void on_flush(png_structp) {}

// Every libpng call sits in this one frame, under its setjmp; it holds no C++ object with a
// destructor, and after a longjmp reads nothing but its (unchanged) parameters.
bool encode_rows(png_structp png, png_infop info, const Image& image) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.width()),
               static_cast<png_uint_32>(image.height()), 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  // Previews are small and served often: a fast zlib level costs little in size.
  png_set_compression_level(png, 6);
  png_write_info(png, info);
  for (int y = 0; y < image.height(); ++y)
    png_write_row(png, reinterpret_cast<png_const_bytep>(image.row(y).data()));
  png_write_end(png, nullptr);
  return true;
}

}  // namespace

std::vector<std::byte> encode_png(const Image& image) {
  if (image.empty()) throw IoError("encode_png: the image is empty");
  std::vector<std::byte> output;
  output.reserve(static_cast<std::size_t>(image.width()) * image.height() + 1024);
  EncodeState state;
  state.output = &output;

  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &state, on_error, on_warning);
  if (!png) throw IoError("encode_png: png_create_write_struct failed");
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    throw IoError("encode_png: png_create_info_struct failed");
  }
  png_set_write_fn(png, &state, on_write, on_flush);
  const bool ok = encode_rows(png, info, image);
  png_destroy_write_struct(&png, &info);
  if (!ok) throw IoError(std::string("encode_png: libpng: ") + state.message);
  return output;
}

void write_png(const std::filesystem::path& path, const Image& image) {
  const std::vector<std::byte> bytes = encode_png(image);
  AtomicFile file(path);
  file.write(bytes);
  file.commit();
}

}  // namespace countershade
