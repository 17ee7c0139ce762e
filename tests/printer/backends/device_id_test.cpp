#include "printer/backends/device_id.h"

#include <gtest/gtest.h>

#include <random>
#include <string>

namespace cp = countershade::printer;

namespace {

TEST(DeviceId, ParsesTheUsualKeys) {
  const auto id =
      cp::parse_device_id("MFG:Z Corporation;MDL:ZPrinter 450;CMD:ZPL,PJL;SN:Z450-0001;");
  EXPECT_EQ(id.manufacturer(), "Z Corporation");
  EXPECT_EQ(id.model(), "ZPrinter 450");
  EXPECT_EQ(id.command_set(), "ZPL,PJL");
  EXPECT_EQ(id.serial(), "Z450-0001");
}

TEST(DeviceId, LongKeysCaseAndWhitespace) {
  const auto id = cp::parse_device_id(
      " manufacturer : HP ;Model:LaserJet 4;COMMAND SET: PCL ; SerialNumber:X1;class:PRINTER");
  EXPECT_EQ(id.manufacturer(), "HP");
  EXPECT_EQ(id.model(), "LaserJet 4");
  EXPECT_EQ(id.command_set(), "PCL");
  EXPECT_EQ(id.serial(), "X1");
  EXPECT_EQ(id.value("CLS"), "PRINTER");  // no final ';' is fine
}

TEST(DeviceId, ValuesMayContainColonsAndFirstDuplicateWins) {
  const auto id = cp::parse_device_id("MFG:A:B;MFG:C;DES:x:y:z;");
  EXPECT_EQ(id.manufacturer(), "A:B");
  EXPECT_EQ(id.value("DES"), "x:y:z");
}

TEST(DeviceId, SkipsJunk) {
  const auto id = cp::parse_device_id(
      ";;novalue;:empty key;MDL:;\0MFG:X;"
      "\xff\xfe:bin;");
  EXPECT_EQ(id.model(), "");
  EXPECT_TRUE(id.fields.contains("MDL"));
  EXPECT_FALSE(id.fields.contains(""));
  EXPECT_TRUE(cp::parse_device_id("").fields.empty());
  EXPECT_TRUE(cp::parse_device_id(";;;;").fields.empty());
}

TEST(DeviceId, EmbeddedNulIsData) {
  const std::string text("MFG:A\0B;MDL:M;", 14);
  const auto id = cp::parse_device_id(text);
  EXPECT_EQ(id.model(), "M");
  EXPECT_EQ(id.manufacturer().size(), 3u);
}

TEST(DeviceId, ReplyLengthPrefix) {
  const unsigned char reply[] = {0x00, 0x08, 'M', 'F', 'G', ':', 'A', ';', 'x', 'x'};
  EXPECT_EQ(cp::device_id_from_reply(reply), "MFG:A;");
  // Little-endian length, as some devices send it.
  const unsigned char little[] = {0x08, 0x00, 'M', 'F', 'G', ':', 'A', ';'};
  EXPECT_EQ(cp::device_id_from_reply(little), "MFG:A;");
  const unsigned char too_long[] = {0x01, 0x00, 'M'};
  EXPECT_FALSE(cp::device_id_from_reply(too_long));
  const unsigned char tiny[] = {0x00};
  EXPECT_FALSE(cp::device_id_from_reply(tiny));
  const unsigned char just_length[] = {0x00, 0x02};
  EXPECT_EQ(cp::device_id_from_reply(just_length), "");
  const unsigned char bad_length[] = {0x00, 0x01, 'x'};
  EXPECT_FALSE(cp::device_id_from_reply(bad_length));
}

TEST(DeviceId, RandomBytesNeverBreakIt) {
  std::mt19937 random(1284);
  std::uniform_int_distribution<int> byte(0, 255), length(0, 300);
  const std::string alphabet = "MFG:MDL;SN: \t\0\xff";
  for (int i = 0; i < 5000; ++i) {
    std::string text(static_cast<std::size_t>(length(random)), '\0');
    for (char& c : text) {
      c = i % 2 ? static_cast<char>(byte(random))
                : alphabet[static_cast<std::size_t>(byte(random)) % alphabet.size()];
    }
    const auto id = cp::parse_device_id(text);
    for (const auto& [key, value] : id.fields) {
      EXPECT_FALSE(key.empty());
      EXPECT_LE(value.size(), text.size());
    }
    std::vector<unsigned char> reply(text.begin(), text.end());
    if (const auto decoded = cp::device_id_from_reply(reply)) {
      EXPECT_LE(decoded->size(), reply.size());
    }
  }
}

}  // namespace
