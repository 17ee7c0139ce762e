#include "engine/io/png_writer.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include <unistd.h>

#include "engine/base/errors.h"
#include "support/preview_test_support.h"

namespace countershade {
namespace {

namespace fs = std::filesystem;

/// An image where every pixel differs from its neighbours, with odd dimensions.
Image pattern(int width, int height) {
  Image image(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      image.at(x, y) = {static_cast<std::uint8_t>(x * 7 + y), static_cast<std::uint8_t>(y * 11),
                        static_cast<std::uint8_t>((x ^ y) * 3)};
  return image;
}

fs::path scratch_dir(const char* name) {
  const fs::path dir = fs::temp_directory_path() /
                       ("countershade_png_" + std::string(name) + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(PngWriter, RoundTripKeepsSizeAndEveryPixel) {
  const Image image = pattern(37, 23);
  const std::vector<std::byte> bytes = encode_png(image);
  ASSERT_GT(bytes.size(), 8u);
  // The PNG signature: \x89 P N G \r \n \x1a \n.
  const unsigned char signature[] = {0x89, 'P', 'N', 'G', 0x0d, 0x0a, 0x1a, 0x0a};
  for (std::size_t i = 0; i < 8; ++i)
    EXPECT_EQ(std::to_integer<unsigned char>(bytes[i]), signature[i]);

  const auto decoded = testing::decode_png(bytes);
  ASSERT_TRUE(decoded.has_value());
  EXPECT_EQ(decoded->width(), 37);
  EXPECT_EQ(decoded->height(), 23);
  EXPECT_TRUE(*decoded == image);
}

TEST(PngWriter, OnePixelAndLargeImages) {
  for (const auto& [w, h] : {std::pair{1, 1}, std::pair{2048, 3}, std::pair{5, 700}}) {
    const Image image = pattern(w, h);
    const auto decoded = testing::decode_png(encode_png(image));
    ASSERT_TRUE(decoded.has_value()) << w << " x " << h;
    EXPECT_TRUE(*decoded == image) << w << " x " << h;
  }
}

TEST(PngWriter, EmptyImageIsAnIoError) {
  EXPECT_THROW(encode_png(Image()), IoError);
  EXPECT_THROW(encode_png(Image(0, 10)), IoError);
}

TEST(PngWriter, ALibpngErrorBecomesAnIoErrorAndTheNextEncodeWorks) {
  // libpng refuses rows wider than its user limit (1e6 pixels) in png_set_IHDR: the error
  // leaves libpng through its longjmp and surfaces here as an exception with its message.
  try {
    encode_png(Image(1'000'001, 1));
    FAIL() << "no error";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("libpng"), std::string::npos) << e.what();
  }
  const Image image = pattern(8, 8);
  EXPECT_TRUE(*testing::decode_png(encode_png(image)) == image);
}

TEST(PngWriter, FileHoldsTheEncodedBytesAndNoTemporaryIsLeft) {
  const fs::path dir = scratch_dir("file");
  const Image image = pattern(40, 30);
  write_png(dir / "out.png", image);
  std::ifstream in(dir / "out.png", std::ios::binary);
  const std::vector<char> file((std::istreambuf_iterator<char>(in)), {});
  const std::vector<std::byte> bytes = encode_png(image);
  ASSERT_EQ(file.size(), bytes.size());
  EXPECT_TRUE(std::equal(file.begin(), file.end(), bytes.begin(),
                         [](char a, std::byte b) { return static_cast<std::byte>(a) == b; }));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
  fs::remove_all(dir);
}

TEST(PngWriter, UnwritableDirectoryIsAnIoErrorAndLeavesNothing) {
  const fs::path dir = scratch_dir("missing");
  EXPECT_THROW(write_png(dir / "no" / "such" / "dir" / "out.png", pattern(4, 4)), IoError);
  EXPECT_FALSE(fs::exists(dir / "no"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace countershade
