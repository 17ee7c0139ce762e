// The multipart parser's verdict must not depend on how the body arrives: the same bytes in one
// piece and one byte at a time (a slow client) are accepted or refused alike. Both cases below
// were found by tests/fuzz/fuzz_multipart; their inputs are in tests/fuzz/corpus/multipart.
#include <gtest/gtest.h>

#include <string>

#include "server/http/multipart_parser.h"

namespace countershade::server {
namespace {

/// "ok" with the part count, or the MultipartError's message.
std::string verdict(const std::string& body, std::size_t chunk, std::size_t header_limit) {
  int parts = 0;
  MultipartParser parser(
      "b", {[&](const PartHeaders&) { ++parts; }, [](std::string_view) {}, [] {}}, header_limit);
  try {
    for (std::size_t at = 0; at < body.size(); at += chunk) parser.feed(body.substr(at, chunk));
    parser.finish();
    return "ok " + std::to_string(parts);
  } catch (const MultipartError& e) {
    return e.what();
  }
}

const std::string kHeader = "Content-Disposition: form-data; name=\"f\"";  // 41 bytes

TEST(MultipartChunking, HeadersOfExactlyTheLimitPassWhicheverTheChunking) {
  const std::string body = "--b\r\n" + kHeader + "\r\n\r\nx\r\n--b--";
  for (std::size_t chunk : {1u, 2u, 3u, 45u, 1000u}) {
    EXPECT_EQ(verdict(body, chunk, kHeader.size()), "ok 1") << "chunk " << chunk;
    EXPECT_EQ(verdict(body, chunk, kHeader.size() - 1), "multipart: part headers too large")
        << "chunk " << chunk;
  }
}

TEST(MultipartChunking, TransportPaddingLimitHoldsWhicheverTheChunking) {
  const auto body = [](std::size_t spaces) {
    return "--b" + std::string(spaces, ' ') + "\r\n" + kHeader + "\r\n\r\nx\r\n--b--";
  };
  for (std::size_t chunk : {1u, 7u, 1000u}) {
    EXPECT_EQ(verdict(body(256), chunk, 16384), "ok 1") << "chunk " << chunk;
    EXPECT_EQ(verdict(body(300), chunk, 16384), "multipart: bad boundary line")
        << "chunk " << chunk;
  }
}

}  // namespace
}  // namespace countershade::server
