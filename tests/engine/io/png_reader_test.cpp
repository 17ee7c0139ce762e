// PNG decoding: what encode_png wrote comes back pixel for pixel; what is not a PNG is refused
// with an IoError naming it.
#include "engine/io/png_reader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>

#include "engine/base/errors.h"
#include "engine/io/png_writer.h"

namespace countershade {
namespace {

using ::testing::HasSubstr;

TEST(PngReader, ReadsBackWhatTheWriterWrote) {
  Image image(7, 5, Rgb8{10, 20, 30});
  image.at(0, 0) = {255, 0, 0};
  image.at(6, 4) = {0, 0, 255};
  image.at(3, 2) = {1, 128, 254};
  const std::vector<std::byte> bytes = encode_png(image);
  EXPECT_EQ(decode_png(bytes), image);
}

TEST(PngReader, RefusesBytesThatAreNoPng) {
  const std::string text = "solid not-a-png\n";
  const auto* data = reinterpret_cast<const std::byte*>(text.data());
  try {
    decode_png(std::span(data, text.size()), "mesh.stl");
    FAIL() << "no error";
  } catch (const IoError& e) {
    EXPECT_THAT(e.what(), HasSubstr("mesh.stl: not a PNG image"));
  }
}

TEST(PngReader, RefusesATruncatedPng) {
  std::vector<std::byte> bytes = encode_png(Image(64, 64, Rgb8{1, 2, 3}));
  bytes.resize(bytes.size() / 2);
  EXPECT_THROW(decode_png(bytes), IoError);
}

TEST(PngReader, AMissingFileIsAnIoErrorNamingIt) {
  try {
    read_png("/nonexistent/photo.png");
    FAIL() << "no error";
  } catch (const IoError& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/photo.png"));
  }
}

}  // namespace
}  // namespace countershade
