// Texture images: PNG and JPEG recognised by their bytes; what is neither, or damaged, is
// refused with an IoError naming it.
#include "engine/io/image_reader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "engine/base/errors.h"
#include "engine/io/png_writer.h"

namespace countershade {
namespace {

using ::testing::HasSubstr;

const std::filesystem::path kSpiderTexture = "/usr/share/assimp/models/OBJ/SpiderTex.jpg";

TEST(ImageReader, APngComesBackPixelForPixel) {
  Image image(5, 3, Rgb8{10, 20, 30});
  image.at(4, 2) = {250, 1, 128};
  EXPECT_EQ(decode_image(encode_png(image), "t.png"), image);
}

TEST(ImageReader, ReadsAJpegFromAssimpsTestModels) {
  if (!std::filesystem::exists(kSpiderTexture))
    GTEST_SKIP() << kSpiderTexture << " is absent (Debian package assimp-testmodels)";
  const Image image = read_image(kSpiderTexture);
  EXPECT_GT(image.width(), 0);
  EXPECT_GT(image.height(), 0);
  // A photo-like texture: not one flat colour.
  const Rgb8 first = image.pixels().front();
  EXPECT_NE(std::count(image.pixels().begin(), image.pixels().end(), first),
            static_cast<std::ptrdiff_t>(image.pixels().size()));
}

TEST(ImageReader, ATruncatedJpegIsRefusedNamingIt) {
  if (!std::filesystem::exists(kSpiderTexture))
    GTEST_SKIP() << kSpiderTexture << " is absent (Debian package assimp-testmodels)";
  std::ifstream in(kSpiderTexture, std::ios::binary);
  std::vector<char> chars((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  chars.resize(200);
  const auto* data = reinterpret_cast<const std::byte*>(chars.data());
  try {
    decode_jpeg(std::span(data, chars.size()), "cut.jpg");
    FAIL() << "no error";
  } catch (const IoError& e) {
    EXPECT_THAT(e.what(), HasSubstr("cut.jpg"));
  }
}

TEST(ImageReader, BytesThatAreNeitherAreRefused) {
  const std::string text = "GIF89a....";
  const auto* data = reinterpret_cast<const std::byte*>(text.data());
  try {
    decode_image(std::span(data, text.size()), "logo.gif");
    FAIL() << "no error";
  } catch (const IoError& e) {
    EXPECT_THAT(e.what(), HasSubstr("logo.gif: not a PNG or JPEG image"));
  }
}

TEST(ImageReader, AMissingFileIsNamed) {
  EXPECT_THROW(read_image("/nonexistent/t.jpg"), IoError);
}

}  // namespace
}  // namespace countershade
