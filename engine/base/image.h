#pragma once
// A small 8-bit RGB raster, rows top to bottom, pixels left to right. Previews are rendered
// into it and encoded to PNG at the I/O edge (engine/io/png_writer.h).

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace countershade {

struct Rgb8 {
  std::uint8_t r = 0, g = 0, b = 0;
  constexpr bool operator==(const Rgb8&) const = default;
};

class Image {
 public:
  Image() = default;
  /// A width x height image filled with one colour; negative sizes count as 0.
  Image(int width, int height, Rgb8 fill = {})
      : width_(width > 0 ? width : 0),
        height_(height > 0 ? height : 0),
        pixels_(static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_), fill) {}

  int width() const { return width_; }
  int height() const { return height_; }
  bool empty() const { return pixels_.empty(); }
  bool contains(int x, int y) const { return x >= 0 && y >= 0 && x < width_ && y < height_; }

  /// Pixel (x, y), x to the right and y down from the top-left corner; unchecked.
  Rgb8& at(int x, int y) { return pixels_[index(x, y)]; }
  const Rgb8& at(int x, int y) const { return pixels_[index(x, y)]; }

  std::span<Rgb8> pixels() { return pixels_; }
  std::span<const Rgb8> pixels() const { return pixels_; }
  std::span<const Rgb8> row(int y) const {
    return std::span<const Rgb8>(pixels_).subspan(index(0, y), static_cast<std::size_t>(width_));
  }

  bool operator==(const Image&) const = default;

 private:
  std::size_t index(int x, int y) const {
    return static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) +
           static_cast<std::size_t>(x);
  }

  int width_ = 0, height_ = 0;
  std::vector<Rgb8> pixels_;
};

}  // namespace countershade
